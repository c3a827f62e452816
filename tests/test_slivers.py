"""Sliver clean-up of print meshes (scarlet_exact.slivers, scarlet_exact.flips) on
constructed caps and needles."""

from __future__ import annotations

import numpy as np
import trimesh

from scarlet_exact import flips
from scarlet_exact.mesh_checks import self_intersections, sliver_faces, surface_defects
from scarlet_exact.slivers import remove_slivers


def _with_cap(height: float) -> tuple[np.ndarray, np.ndarray, int]:
    """An icosphere with one face (a, b, x) split at a point c just off the middle of ab
    (``height`` towards x): a cap (a, b, c) with an angle near 180° at c and no short
    edge. Returns the vertices, faces and the cap's index."""
    sphere = trimesh.creation.icosphere(2)
    vertices, faces = np.asarray(sphere.vertices), np.asarray(sphere.faces)
    a, b, x = faces[0]
    middle = 0.5 * (vertices[a] + vertices[b])
    towards = vertices[x] - middle
    c = len(vertices)
    vertices = np.vstack([vertices, middle + height * towards / np.linalg.norm(towards)])
    split = np.array([[a, b, c], [b, x, c], [x, a, c]])
    return vertices, np.vstack([split, faces[1:]]), 0


def test_a_cap_is_flipped_away() -> None:
    vertices, faces, cap = _with_cap(1e-4)
    assert sliver_faces(vertices, faces, 1.0, 0.0).tolist() == [cap]
    flip = flips.sliver_flips(vertices, faces, np.array([cap]), 0.01, np.zeros(0, np.int64))
    assert flip.face.tolist() == [cap] and len(flip.neighbour) == 1
    a, b, c = faces[cap]
    d = (set(faces[flip.neighbour[0]]) - {a, b}).pop()
    assert flip.new_face.tolist() == [[c, a, d]] and flip.new_neighbour.tolist() == [[d, b, c]]
    before = trimesh.Trimesh(vertices, faces, process=False).volume
    clean_vertices, clean_faces = remove_slivers(vertices, faces, 1.0, 0.0, 0.01, 1e-9)
    assert len(clean_faces) == len(faces)  # flipped, not collapsed: every edge is long
    assert len(sliver_faces(clean_vertices, clean_faces, 1.0, 0.0)) == 0
    assert surface_defects(clean_faces, len(clean_vertices)) == (0, 0)
    assert len(self_intersections(clean_vertices, clean_faces, 1e-9)) == 0
    after = trimesh.Trimesh(clean_vertices, clean_faces, process=False).volume
    # The flip sweeps the thin tetrahedron (a, b, c, d): about 1e-4 of a face's area.
    assert abs(after - before) < 1e-4 * np.linalg.norm(vertices[a] - vertices[b]) ** 2


def test_a_cap_too_high_for_a_flip_goes_with_its_vertex() -> None:
    # The cap is 1e-3 off ab within a face tilted about 0.2 rad from its neighbour: the
    # flip would move the surface by about 2e-4.
    vertices, faces, cap = _with_cap(1e-3)
    no_refusals = np.zeros(0, np.int64)
    assert len(flips.sliver_flips(vertices, faces, np.array([cap]), 1e-3, no_refusals).face) == 1
    assert len(flips.sliver_flips(vertices, faces, np.array([cap]), 1e-4, no_refusals).face) == 0
    # c, of valence 3 and in the plane of its fan, is removed instead: the face (a, b, x)
    # comes back whole.
    clean_vertices, clean_faces = remove_slivers(vertices, faces, 1.0, 0.0, 1e-4, 1e-9)
    sphere = trimesh.creation.icosphere(2)
    assert len(clean_faces) == len(sphere.faces) and len(clean_vertices) == len(sphere.vertices)
    assert np.allclose(clean_vertices, sphere.vertices)
    assert len(sliver_faces(clean_vertices, clean_faces, 1.0, 0.0)) == 0
    # A refused edge is not flipped either, whatever the tolerance.
    edge = min(faces[cap, :2]) * len(vertices) + max(faces[cap, :2])
    assert (
        len(flips.sliver_flips(vertices, faces, np.array([cap]), 1.0, np.array([edge])).face) == 0
    )


def test_a_needle_is_collapsed() -> None:
    sphere = trimesh.creation.icosphere(2)
    vertices = np.array(sphere.vertices)
    faces = np.asarray(sphere.faces)
    a, b, _ = faces[0]
    vertices[b] = vertices[a] + 1e-4 * (vertices[b] - vertices[a])  # edge ab nearly zero
    assert len(sliver_faces(vertices, faces, 1.0, 0.0)) >= 2
    clean_vertices, clean_faces = remove_slivers(vertices, faces, 1.0, 0.0, 0.01, 1e-9)
    assert len(clean_faces) == len(faces) - 2 and len(clean_vertices) == len(vertices) - 1
    assert len(sliver_faces(clean_vertices, clean_faces, 1.0, 0.0)) == 0
    assert surface_defects(clean_faces, len(clean_vertices)) == (0, 0)


def test_disjoint_changes_share_no_vertex() -> None:
    owner = np.array([0, 0, 1, 1, 2, 2])
    vertex = np.array([1, 2, 2, 3, 4, 5])
    assert flips.disjoint(owner, vertex, 3, 6).tolist() == [True, False, True]


def test_a_cap_on_a_crease_is_flipped_as_a_hinge() -> None:
    # A cube's top face split at c, 1e-4 inside the top from the middle of a cube edge
    # ab: the cap (a, b, c) lies on the crease, its neighbour across ab on a side face.
    box = trimesh.creation.box()
    vertices, faces = np.asarray(box.vertices), np.asarray(box.faces)
    top = np.flatnonzero(np.isclose(vertices[faces][:, :, 2], 0.5).all(axis=1))[0]
    a, b, x = faces[top]
    if not np.isclose(np.linalg.norm(vertices[a] - vertices[b]), 1.0):
        a, b, x = b, x, a  # take a side of the square, not its diagonal
    middle = 0.5 * (vertices[a] + vertices[b])
    towards = vertices[x] - middle
    towards -= (towards @ (vertices[b] - vertices[a])) * (vertices[b] - vertices[a])
    c = len(vertices)
    vertices = np.vstack([vertices, middle + 1e-4 * towards / np.linalg.norm(towards)])
    faces = np.vstack([[[a, b, c], [b, x, c], [x, a, c]], np.delete(faces, top, axis=0)])
    assert sliver_faces(vertices, faces, 1.0, 0.0).tolist() == [0]
    # The two old faces face different ways: only the hinge rule allows the flip.
    flip = flips.sliver_flips(vertices, faces, np.array([0]), 1e-3, np.zeros(0, np.int64))
    assert len(flip.face) == 1
    assert (
        len(flips.sliver_flips(vertices, faces, np.array([0]), 1e-5, np.zeros(0, np.int64)).face)
        == 0
    )
    clean_vertices, clean_faces = remove_slivers(vertices, faces, 1.0, 0.0, 1e-3, 1e-9)
    assert len(sliver_faces(clean_vertices, clean_faces, 1.0, 0.0)) == 0
    assert surface_defects(clean_faces, len(clean_vertices)) == (0, 0)
    volume = trimesh.Trimesh(clean_vertices, clean_faces, process=False).volume
    assert abs(volume - 1.0) < 1e-4  # the flip sweeps a sliver of the cube's corner
