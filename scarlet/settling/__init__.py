"""What an aggregate does in a fluid: shape descriptors and terminal settling velocity.

* :mod:`~scarlet.settling.descriptors` — L ≥ I ≥ S, elongation, flatness, d_eq, areas,
  sphericity and mean projected area of a body;
* :mod:`~scarlet.settling.ellipsoid` — their closed forms for an ellipsoid.
"""
