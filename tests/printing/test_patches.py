"""Local patches of a closed mesh (scarlet.printing.cleanup.patches) and the box query they use
(scarlet.printing.checks.crossings.faces_meeting), and the sliver clean-up's collapse rule.
"""

from __future__ import annotations

import numpy as np
import trimesh

from scarlet.printing.checks import crossings
from scarlet.printing.checks.mesh_checks import sliver_faces, surface_defects
from scarlet.printing.cleanup import patches, slivers


def test_meeting_pairs_are_exactly_the_boxes_that_overlap() -> None:
    rng = np.random.default_rng(3)
    tri = rng.random((2000, 1, 3)) + 0.05 * rng.standard_normal((2000, 3, 3))
    low, high = crossings.triangle_boxes(tri)
    query_low = rng.random((40, 3))
    query_high = query_low + 0.08 * rng.random((40, 3))
    query, triangle = crossings.meeting_pairs(
        crossings.box_tree(low, high), low, high, query_low, query_high
    )
    meet = ((low[:, None, :] <= query_high[None]) & (query_low[None] <= high[:, None, :])).all(
        axis=2
    )
    expected = np.column_stack(np.nonzero(meet.T))
    found = np.column_stack([query, triangle])
    assert np.array_equal(np.unique(found, axis=0), expected)  # np.nonzero: sorted rows
    assert len(np.unique(found, axis=0)) == len(found)  # each pair once
    assert 0 < len(query) < meet.size


def _sphere() -> tuple[np.ndarray, np.ndarray]:
    sphere = trimesh.creation.icosphere(4)
    return np.asarray(sphere.vertices), np.asarray(sphere.faces, dtype=np.int64)


def test_a_patch_sees_every_face_of_its_corners() -> None:
    vertices, faces = _sphere()
    seeds = np.array([0, 1, 700])
    patch = patches.local_patch(vertices, faces, seeds, rings=2)
    editable = set(patch.editable_ids.tolist())
    assert set(seeds.tolist()) <= editable
    whole = patch.vertex_ids[patch.faces]  # the patch's faces in whole-mesh vertices
    frozen_rows, editable_rows = whole[: patch.n_frozen], whole[patch.n_frozen :]
    assert np.array_equal(editable_rows, faces[patch.editable_ids])
    # Every corner of an editable face has all its faces in the patch.
    corners = np.unique(editable_rows)
    around = np.flatnonzero(np.isin(faces, corners).any(axis=1))
    in_patch = {tuple(row) for row in whole.tolist()}
    assert all(tuple(faces[k]) in in_patch for k in around)
    # A movable vertex's faces are all editable; the others touch a frozen face or none.
    for local in np.flatnonzero(patch.movable):
        vertex = patch.vertex_ids[local]
        assert set(np.flatnonzero((faces == vertex).any(axis=1)).tolist()) <= editable
    frozen_vertices = np.unique(frozen_rows)
    assert not patch.movable[np.searchsorted(patch.vertex_ids, frozen_vertices)].any()
    assert len(whole) < len(faces) // 4  # local: a small part of the mesh


def test_splicing_an_unchanged_patch_gives_the_same_surface() -> None:
    vertices, faces = _sphere()
    patch = patches.local_patch(vertices, faces, np.array([5, 900]), rings=2)
    spliced = patches.splice(faces, patch, patch.faces)
    assert sorted(map(tuple, spliced.tolist())) == sorted(map(tuple, faces.tolist()))


def test_new_faces_are_tested_against_the_faces_outside_the_patch_only() -> None:
    vertices, faces = _sphere()
    patch = patches.local_patch(vertices, faces, np.array([0]), rings=1)
    outside = patches.Outside(vertices, faces, patch)
    inside = set(patch.editable_ids.tolist()) | set(patch.frozen_ids.tolist())
    far = next(k for k in range(len(faces)) if k not in inside)
    near = patch.editable_ids[0]

    def piercing(face: int) -> np.ndarray:
        """A thin triangle through the middle of ``face``, along its normal."""
        corners = vertices[faces[face]]
        centre, normal = corners.mean(axis=0), np.cross(*(corners[1:] - corners[0]))
        normal /= np.linalg.norm(normal)
        side = corners[0] - centre
        return np.array([centre - 0.01 * normal, centre + 0.01 * normal, centre + 0.2 * side])

    found = outside.crossing(np.stack([piercing(far), piercing(near)]), 1e-9)
    assert found.tolist() == [True, False]  # the patch's own faces are not outside


def _flat_box_with_short_edge(lift: float) -> tuple[np.ndarray, np.ndarray, int, int]:
    """A unit cube subdivided three times (edges 1/8), one vertex v inside the top face
    moved to 0.02 from its neighbour u (and ``lift`` off the face): its thin faces have
    areas about 1e-3. Returns vertices, faces, u, v.
    """
    box = trimesh.creation.box()
    for _ in range(3):
        box = box.subdivide()
    vertices, faces = np.array(box.vertices), np.asarray(box.faces, dtype=np.int64)
    top = np.flatnonzero(
        np.isclose(vertices[:, 2], 0.5) & (np.abs(vertices[:, :2]).max(axis=1) < 0.3)
    )
    v = top[0]
    ring = np.unique(faces[(faces == v).any(axis=1)])
    u = ring[ring != v][0]
    step = vertices[v] - vertices[u]
    vertices[v] = vertices[u] + 0.02 * step / np.linalg.norm(step) + [0.0, 0.0, lift]
    return vertices, faces, u, v


def test_a_short_edge_in_a_flat_face_is_collapsed_though_longer_than_the_tolerance() -> None:
    vertices, faces, u, v = _flat_box_with_short_edge(0.0)
    assert len(sliver_faces(vertices, faces, 1.0, 2e-3)) >= 2
    # Twice the tolerance long, but v is in the plane of the faces it moves into.
    assert slivers._moves_within(vertices, faces, np.array([[u, v]]), 0.01).all()
    clean_vertices, clean_faces = slivers.remove_slivers(vertices, faces, 1.0, 2e-3, 0.01, 1e-9)
    assert len(sliver_faces(clean_vertices, clean_faces, 1.0, 2e-3)) == 0
    assert surface_defects(clean_faces, len(clean_vertices)) == (0, 0)
    volume = trimesh.Trimesh(clean_vertices, clean_faces, process=False).volume
    assert abs(volume - 1.0) < 1e-12  # nothing left the cube's faces


def test_a_collapse_that_moves_the_surface_too_far_is_refused() -> None:
    vertices, faces, u, v = _flat_box_with_short_edge(0.015)
    pair = np.array([[u, v]])
    assert not slivers._moves_within(vertices, faces, pair, 0.01).any()
    assert slivers._moves_within(vertices, faces, pair, 0.02).all()
