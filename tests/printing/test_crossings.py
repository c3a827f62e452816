"""The independent crossing check of print meshes (scarlet.printing.checks.crossings): the compiled
kernel against the numpy reference, and both against analytic cases and brute force.
"""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from scarlet.printing.checks import compiled_crossings, crossings
from scarlet.printing.checks.mesh_checks import self_intersections

TOL = 1e-9
UNIT = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])  # in the plane z = 0

#: Second triangles against UNIT, and whether they cross it.
CASES = {
    "pierces the interior": ([[0.2, 0.2, -0.5], [0.3, 0.2, 0.5], [0.25, 0.4, 0.5]], True),
    "passes through an edge": ([[0.5, -0.2, -0.5], [0.5, 0.2, -0.5], [0.5, 0.0, 0.5]], True),
    "corner on the face": ([[0.2, 0.2, 0.0], [0.3, 0.2, 1.0], [0.2, 0.3, 1.0]], False),
    "corner just below the tolerance": (
        [[0.2, 0.2, -0.5 * TOL], [0.3, 0.2, 1.0], [0.2, 0.3, 1.0]],
        False,
    ),
    "edge on the face": ([[0.2, 0.2, 0.0], [0.4, 0.2, 0.0], [0.3, 0.2, 1.0]], False),
    "meets at a corner": ([[1.0, 0.0, 0.0], [2.0, 0.0, 1.0], [2.0, 1.0, -1.0]], False),
    "meets along an edge": ([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.5, 0.0, 1.0]], False),
    "coplanar overlap": ([[0.1, 0.1, 0.0], [0.9, 0.05, 0.0], [0.1, 0.8, 0.0]], False),
    "parallel planes": ([[0.1, 0.1, 0.1], [0.9, 0.05, 0.1], [0.1, 0.8, 0.1]], False),
    "crosses the plane beside it": ([[2.0, 2.0, -1.0], [3.0, 2.0, 1.0], [2.0, 3.0, 1.0]], False),
    "disjoint": ([[5.0, 5.0, 5.0], [6.0, 5.0, 5.0], [5.0, 6.0, 5.0]], False),
    "degenerate (a segment)": ([[0.2, 0.2, -1.0], [0.2, 0.2, 1.0], [0.2, 0.2, 0.5]], False),
}


def _pairs() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    second = np.array([case for case, _ in CASES.values()], dtype=float)
    first = np.broadcast_to(UNIT, second.shape).copy()
    return first, second, np.array([expected for _, expected in CASES.values()])


def test_reference_test_on_constructed_pairs() -> None:
    first, second, expected = _pairs()
    assert crossing(first, second).tolist() == expected.tolist()
    # The test is symmetric, and blind to how the corners are numbered.
    assert crossing(second, first).tolist() == expected.tolist()
    assert crossing(first[:, ::-1], np.roll(second, 1, axis=1)).tolist() == expected.tolist()


def crossing(first: np.ndarray, second: np.ndarray) -> np.ndarray:
    return crossings.crossing(first, second, TOL)


@pytest.mark.numba
def test_kernel_agrees_with_the_reference_on_constructed_pairs() -> None:
    first, second, expected = _pairs()
    assert compiled_crossings.pairs_cross(first, second, TOL).tolist() == expected.tolist()
    assert compiled_crossings.pairs_cross(second, first, TOL).tolist() == expected.tolist()


@pytest.mark.numba
def test_kernel_agrees_with_the_reference_on_random_pairs() -> None:
    rng = np.random.default_rng(5)
    first = rng.uniform(0.0, 1.0, (20_000, 3, 3))
    second = rng.uniform(0.0, 1.0, (20_000, 3, 3))
    # Near misses too: corners of the second put on the first's plane, or within TOL of it.
    snap = second[:2000].copy()
    normal = np.cross(first[:2000, 1] - first[:2000, 0], first[:2000, 2] - first[:2000, 0])
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    height = np.einsum("pd,pd->p", snap[:, 0] - first[:2000, 0], normal)
    snap[:, 0] -= (height - rng.choice([0.0, 0.5 * TOL, 3 * TOL], 2000))[:, None] * normal
    second[:2000] = snap
    reference = crossings.crossing(first, second, TOL)
    assert 0.1 < reference.mean() < 0.5  # a real mix of crossing and apart
    assert np.array_equal(compiled_crossings.pairs_cross(first, second, TOL), reference)


def _two_spheres(subdivisions: int = 3) -> trimesh.Trimesh:
    one = trimesh.creation.icosphere(subdivisions)
    other = one.copy()
    other.apply_translation([0.9, 0.3, 0.2])
    far = one.copy()
    far.apply_translation([5.0, 0.0, 0.0])  # a third sphere touching nothing
    return trimesh.util.concatenate([one, other, far])


def _brute_force(mesh: trimesh.Trimesh) -> np.ndarray:
    """Every pair of faces sharing no edge, tested with the reference test."""
    faces = np.asarray(mesh.faces)
    tri = np.asarray(mesh.vertices)[faces]
    i, j = np.triu_indices(len(faces), 1)
    bad = np.zeros(len(faces), dtype=bool)
    for part in np.array_split(np.arange(len(i)), 40):
        a, b = i[part], j[part]
        apart = (faces[a][:, :, None] == faces[b][:, None, :]).sum(axis=(1, 2)) < 2
        a, b = a[apart], b[apart]
        hit = crossings.crossing(tri[a], tri[b], TOL)
        bad[a[hit]] = bad[b[hit]] = True
    return np.flatnonzero(bad)


def test_numpy_path_finds_what_brute_force_finds(monkeypatch) -> None:
    mesh = _two_spheres(2)
    expected = _brute_force(mesh)
    assert len(expected) > 20 and expected.max() < 2 * len(mesh.faces) // 3
    # Tiny batches: the bounded-memory paths (split node pairs, chunked pairs) are used.
    monkeypatch.setattr(crossings, "NODE_BATCH", 7)
    monkeypatch.setattr(crossings, "PAIR_BATCH", 200)
    found = self_intersections(mesh.vertices, mesh.faces, TOL, compiled=False)
    assert np.array_equal(found, expected)


@pytest.mark.numba
def test_kernel_and_numpy_paths_find_the_same_faces() -> None:
    mesh = _two_spheres(4)
    numpy_path = self_intersections(mesh.vertices, mesh.faces, TOL, compiled=False)
    kernel = self_intersections(mesh.vertices, mesh.faces, TOL, compiled=True)
    assert len(numpy_path) > 100 and np.array_equal(kernel, numpy_path)
    subset = np.arange(0, len(mesh.faces), 5)
    numpy_part = self_intersections(mesh.vertices, mesh.faces, TOL, subset, compiled=False)
    kernel_part = self_intersections(mesh.vertices, mesh.faces, TOL, subset, compiled=True)
    assert np.array_equal(kernel_part, numpy_part)
    small = np.arange(0, len(mesh.faces), 50)  # checked by the subset's own tree
    assert len(small) * 20 < len(mesh.faces)
    assert np.array_equal(
        self_intersections(mesh.vertices, mesh.faces, TOL, small, compiled=True),
        self_intersections(mesh.vertices, mesh.faces, TOL, small, compiled=False),
    )
    # Pairs with a face of the subset: each such face found, and only crossing faces.
    assert np.isin(subset[np.isin(subset, numpy_path)], numpy_part).all()
    assert np.isin(numpy_part, numpy_path).all() and len(numpy_part) < len(numpy_path)


def test_faces_sharing_a_vertex_cross_only_beyond_it() -> None:
    # A fan around vertex 0 with one face folded back through its neighbour's neighbour.
    vertices = np.array(
        [
            [0, 0, 0],
            [1, 0, 0],
            [0, 1, 0],
            [-1, 0, 0],
            [0, -1, 0],
            [0.5, 0.4, -0.3],
            [0.3, 0.5, 0.4],
        ],
        dtype=float,
    )
    flat = np.array([[0, 1, 2], [0, 2, 3], [0, 3, 4], [0, 4, 1]])
    folded = np.vstack([flat, [[0, 5, 6]]])  # shares only vertex 0 with the fan, pierces (0, 1, 2)
    for use_kernel in [False] + [True] * compiled_crossings.AVAILABLE:
        assert len(self_intersections(vertices, flat, TOL, compiled=use_kernel)) == 0
        found = self_intersections(vertices, folded, TOL, compiled=use_kernel)
        assert found.tolist() == [0, 4]


def test_a_closed_mesh_and_separate_bodies_do_not_cross() -> None:
    mesh = trimesh.creation.icosphere(3)
    far = mesh.copy()
    far.apply_translation([2.0 + 1e-6, 0.0, 0.0])  # just apart
    both = trimesh.util.concatenate([mesh, far])
    for use_kernel in [False] + [True] * compiled_crossings.AVAILABLE:
        assert len(self_intersections(both.vertices, both.faces, TOL, compiled=use_kernel)) == 0
        assert len(self_intersections(both.vertices[:3], [[0, 1, 2]], TOL)) == 0


def test_tree_boxes_hold_their_triangles() -> None:
    mesh = _two_spheres(2)
    tri = np.asarray(mesh.vertices)[np.asarray(mesh.faces)]
    low, high = crossings.triangle_boxes(tri)
    assert np.array_equal(low, tri.min(axis=1)) and np.array_equal(high, tri.max(axis=1))
    tree = crossings.box_tree(low, high)
    assert sorted(tree.order) == list(range(len(tri)))
    leaf = tree.n_leaves + np.argsort(tree.order) // crossings.LEAF_SIZE
    node = leaf.copy()
    while (node >= 1).all():  # every ancestor's box holds the triangle's box
        assert (tree.low[node] <= low).all() and (tree.high[node] >= high).all()
        node //= 2
