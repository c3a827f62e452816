"""Test support for backend authors: the contract suite and a minimal worked example.

:class:`BackendContract` (:mod:`scarlet.testing.contract`) runs every check of the
backend contract against a backend; :class:`MinimalBackend`
(:mod:`scarlet.testing.minimal_backend`) is the smallest complete backend.
"""

from scarlet.testing.contract import BackendContract
from scarlet.testing.minimal_backend import BallBody, BallScene, MinimalBackend, backend_available

__all__ = ["BackendContract", "BallBody", "BallScene", "MinimalBackend", "backend_available"]
