"""The collision-backend contract, the registry of installed backends, their CLI flags."""
