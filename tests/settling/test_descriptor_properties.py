"""Property tests of the descriptors and the terminal velocity on random bodies.

Random point clouds of random proportions (their convex hulls are the bodies): the
extents are ordered and bounded by the box, the descriptors do not change under a
rigid motion and scale with the body, and a larger or denser body of the same shape
falls faster. The number of examples comes from the hypothesis profile in force (see
tests/reliability/conftest.py); no deadline, as the machine may be loaded.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from scarlet.settling.descriptors import envelope_descriptors
from scarlet.settling.fluid import air
from scarlet.settling.terminal import terminal_velocity


@st.composite
def clouds(draw: st.DrawFn) -> np.ndarray:
    """12–200 normal points stretched along three random axes."""
    seed = draw(st.integers(0, 2**32 - 1))
    count = draw(st.integers(12, 200))
    axes = draw(st.lists(st.floats(0.05, 1.0), min_size=3, max_size=3))
    return np.random.default_rng(seed).normal(size=(count, 3)) * axes


@settings(deadline=None)
@given(clouds(), st.integers(0, 2**32 - 1), st.floats(1e-3, 1e3))
def test_descriptors_are_ordered_invariant_and_scale_with_the_body(points, seed, factor):
    found = envelope_descriptors(points)
    assert found.length >= found.width >= found.thickness > 0
    assert 0 < found.elongation <= 1 and 0 < found.flatness <= 1 + 1e-12
    assert 0 < found.sphericity <= 1 + 1e-9  # the sphere has the least area for its volume
    # Every caliper is at most the diameter; the body fits in an L × I × S·(…) box.
    assert found.volume <= found.length * found.width * found.thickness * (1 + 1e-9)
    moved = points @ Rotation.random(random_state=seed).as_matrix().T + [3.0, -1.0, 7.0]
    again = envelope_descriptors(moved * factor)
    expected = found.scaled(factor)
    for field in ("length", "width", "thickness", "volume", "surface_area", "sphericity"):
        assert getattr(again, field) == pytest.approx(getattr(expected, field), rel=1e-7), field


@settings(deadline=None)
@given(clouds(), st.floats(1e-5, 1e-2), st.floats(1.5, 4.0), st.floats(100.0, 3000.0))
def test_a_larger_or_denser_body_of_the_same_shape_falls_faster(points, size, growth, density):
    body = envelope_descriptors(points)
    body = body.scaled(size / body.equivalent_diameter)
    gas = air()
    slow = terminal_velocity(body, density, gas).velocity
    assert terminal_velocity(body.scaled(growth), density, gas).velocity > slow
    assert terminal_velocity(body, density * growth, gas).velocity > slow
    assert math.isfinite(slow) and slow > 0
