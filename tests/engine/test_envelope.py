"""The hull tracker's compiled kernel and local closure check against their references."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial import ConvexHull

import scarlet.metrics.envelope as envelope
from scarlet.metrics.envelope import HullTracker, beyond_masks


def _hull_planes(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    points = rng.normal(size=(300, 3))
    hull = ConvexHull(points)
    return points[hull.vertices], hull.equations


@pytest.mark.numba
def test_compiled_beyond_masks_equal_the_numpy_reference() -> None:
    rng = np.random.default_rng(5)
    vertices, planes = _hull_planes(rng)
    # Points well inside, well outside, and on the hull (its own vertices: heights at
    # round-off of zero, on either side of the tolerance).
    points = np.vstack([0.3 * rng.normal(size=(200, 3)), 1.5 * rng.normal(size=(20, 3)), vertices])
    for tolerance in (0.0, 1e-12, 1e-3):
        compiled = beyond_masks(points, planes, tolerance, jit=True)
        reference = beyond_masks(points, planes, tolerance, jit=False)
        for got, want in zip(compiled, reference, strict=True):
            np.testing.assert_array_equal(got, want)
        assert 0 < compiled[0].sum() < len(points) and 0 < compiled[1].sum() < len(planes)
    inside, none_seen = beyond_masks(0.1 * rng.normal(size=(50, 3)), planes, 1e-12)
    assert not inside.any() and not none_seen.any()


def test_local_closure_check_agrees_with_the_whole_surface(monkeypatch) -> None:
    # Every patch the tracker makes, and broken copies of it, are judged by the local
    # check exactly as by the check of the whole surface.
    rng = np.random.default_rng(8)
    tracker = HullTracker()
    local = envelope._patch_far_vertices
    compared = []

    def both(removed, around, patch, span):
        kept = tracker._triangles[~np.isin(_rows(tracker._triangles), _rows(removed))]
        broken = [patch, patch[:-1], patch[:, [0, 2, 1]], np.vstack([patch, patch[:1]])]
        for candidate in broken:
            want = envelope._opposite_vertices(np.vstack([kept, candidate]))
            got = local(removed, around, candidate, span)
            if want is None:
                assert got is None
            else:
                np.testing.assert_array_equal(got, want[-len(candidate) :])
        compared.append(1)
        return local(removed, around, patch, span)

    monkeypatch.setattr(envelope, "_patch_far_vertices", both)
    for k in range(30):
        centre = rng.normal(size=3) * (0.3 if k % 3 == 0 else 1.5)
        direction = rng.normal(size=(60, 3))
        tracker.add(centre + 0.4 * direction / np.linalg.norm(direction, axis=1, keepdims=True))
    assert len(compared) > 10


def _rows(triangles: np.ndarray) -> np.ndarray:
    """One number per triangle (its vertex indices), to match rows."""
    return (triangles.astype(np.int64) * [1 << 40, 1 << 20, 1]).sum(axis=1)


@pytest.mark.numba
def test_tracker_volumes_are_the_same_bits_with_and_without_the_kernel(monkeypatch) -> None:
    rng = np.random.default_rng(2)
    bodies = [rng.normal(size=3) * 2.0 + 0.5 * rng.normal(size=(80, 3)) for _ in range(40)]
    volumes = {}
    for threshold in (0, 10**18):  # the kernel at once, or never
        monkeypatch.setattr(envelope, "NUMPY_HEIGHTS", threshold)
        tracker = HullTracker()
        volumes[threshold] = [tracker.add(body) for body in bodies]
    assert volumes[0] == volumes[10**18]
