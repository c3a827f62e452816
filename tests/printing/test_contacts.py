"""Faces that touch another face (scarlet.printing.checks.contacts): the cases a strict mesh
checker flags, and those it must not.
"""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from scarlet.printing.checks import compiled_crossings
from scarlet.printing.checks.contacts import pair_contacts
from scarlet.printing.checks.crossings import crossing
from scarlet.printing.checks.mesh_checks import new_faces, touching_faces
from tests.support.paths import TEST_DATA

TOL = 1e-9
BASE = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])


def _contact(first, second, first_ids=(0, 1, 2), second_ids=(3, 4, 5)) -> bool:
    return bool(
        pair_contacts(
            np.asarray(first, float)[None],
            np.asarray(second, float)[None],
            np.asarray(first_ids)[None],
            np.asarray(second_ids)[None],
            TOL,
        )[0]
    )


def test_an_edge_lying_on_a_face_touches_and_lifting_it_parts_them() -> None:
    # A wall standing on the base triangle: its lower edge lies in the base's plane.
    wall = [[0.2, 0.2, 0.0], [0.4, 0.2, 0.0], [0.3, 0.2, 0.5]]
    assert _contact(BASE, wall)
    assert not crossing(BASE[None], np.asarray(wall)[None], TOL)[0]  # only touching
    lifted = np.asarray(wall) + np.array([0.0, 0.0, 1e-6])
    assert not _contact(BASE, lifted)
    # A corner on the face touches too; a crossing is a contact.
    assert _contact(BASE, [[0.2, 0.2, 0.0], [0.4, 0.2, 0.3], [0.3, 0.4, 0.5]])
    assert _contact(BASE, [[0.2, 0.2, -0.5], [0.4, 0.2, 0.5], [0.3, 0.4, 0.5]])


def test_coplanar_faces_touch_only_where_they_overlap() -> None:
    overlapping = [[0.2, 0.2, 0.0], [1.2, 0.2, 0.0], [0.2, 1.2, 0.0]]
    apart = [[0.8, 0.8, 0.0], [1.8, 0.8, 0.0], [0.8, 1.8, 0.0]]
    inside = [[0.1, 0.1, 0.0], [0.3, 0.1, 0.0], [0.1, 0.3, 0.0]]
    assert _contact(BASE, overlapping)
    assert _contact(BASE, inside) and _contact(inside, BASE)  # no edges meet: containment
    assert not _contact(BASE, apart)


def test_faces_sharing_a_corner_touch_only_beyond_it() -> None:
    # In one plane: a fan around the corner (angles apart) does not touch; a face
    # folded back over its neighbour (angles overlap) does.
    beside = [[0.0, 0.0, 0.0], [-1.0, 0.5, 0.0], [-1.0, -0.5, 0.0]]
    folded = [[0.0, 0.0, 0.0], [1.0, 0.5, 0.0], [0.5, 1.0, 0.0]]
    assert not _contact(BASE, beside, (0, 1, 2), (0, 4, 5))
    assert _contact(BASE, folded, (0, 1, 2), (0, 4, 5))
    # In two planes: hinged at the corner (a tent) does not touch; a face whose edge
    # runs along the other face from the shared corner does.
    tent = [[0.0, 0.0, 0.0], [-1.0, 0.0, 1.0], [0.0, -1.0, 1.0]]
    along = [[0.0, 0.0, 0.0], [0.5, 0.5, 0.0], [0.5, 0.5, 1.0]]
    assert not _contact(BASE, tent, (0, 1, 2), (0, 4, 5))
    assert _contact(BASE, along, (0, 1, 2), (0, 4, 5))


PATHS = [False, pytest.param(True, marks=pytest.mark.numba)]


@pytest.mark.parametrize("compiled", PATHS)
def test_a_closed_surface_has_no_contacts_until_two_parts_touch(compiled) -> None:
    def contact_faces(vertices, faces, tol, subset=None):
        return touching_faces(vertices, faces, tol, subset, compiled=compiled)

    ball = trimesh.creation.icosphere(subdivisions=2)
    assert len(contact_faces(ball.vertices, ball.faces, TOL)) == 0
    # A second ball resting on the first: its lowest vertex on a face of the first.
    lowest = ball.vertices[np.argmin(ball.vertices[:, 2])]
    top_face = np.argmax(ball.triangles_center[:, 2])
    target = ball.triangles_center[top_face]
    normal = ball.face_normals[top_face]
    # Rotate the second ball so that its lowest vertex points along the face normal.
    rotation = trimesh.geometry.align_vectors(lowest / np.linalg.norm(lowest), -normal)[:3, :3]
    second = ball.vertices @ rotation.T
    tip = second[np.argmin(second @ normal)]
    second = second + (target - tip)
    vertices = np.vstack([ball.vertices, second])
    faces = np.vstack([ball.faces, ball.faces + len(ball.vertices)])
    touching = contact_faces(vertices, faces, TOL)
    assert top_face in touching
    assert np.all(np.isin(touching, np.arange(len(faces))))
    assert 1 < len(touching) <= 1 + 6  # the face and the faces around the tip
    apart = np.vstack([ball.vertices, second + 1e-6 * normal])
    assert len(contact_faces(apart, faces, TOL)) == 0
    # Testing only the pairs of some faces: those of the touching ones find them all,
    # those of faces far from the contact none.
    assert np.array_equal(contact_faces(vertices, faces, TOL, subset=[top_face]), touching)
    far = np.argsort(ball.triangles_center[:, 2])[:50]
    assert len(contact_faces(vertices, faces, TOL, subset=far)) == 0


def test_new_faces_are_found_by_position_whatever_the_numbering() -> None:
    ball = trimesh.creation.icosphere(subdivisions=1)
    vertices, faces = np.asarray(ball.vertices), np.asarray(ball.faces)
    order = np.random.default_rng(0).permutation(len(vertices))  # renumbered vertices
    renumbered = np.empty_like(order)
    renumbered[order] = np.arange(len(order))
    moved = vertices[order].copy()
    faces_after = renumbered[faces][:, [1, 2, 0]]  # corners also rotated
    edited = np.flatnonzero((faces == 3).any(axis=1))  # the faces around vertex 3 ...
    moved[renumbered[3]] += 0.01  # ... change when it moves
    found = new_faces(vertices, faces, moved, faces_after)
    assert np.array_equal(found, edited)
    # A flip among old vertices makes new faces too; against nothing, every face is new.
    p, q, r = faces_after[10]
    j = next(k for k, row in enumerate(faces_after) if k != 10 and {p, q} <= set(row))
    (s,) = set(faces_after[j]) - {p, q}
    flipped = faces_after.copy()
    flipped[10], flipped[j] = [p, s, r], [s, q, r]
    assert set(new_faces(vertices, faces, vertices[order], flipped)) == {10, j}
    assert np.array_equal(new_faces(vertices[:0], faces[:0], moved, faces_after), np.arange(80))


@pytest.mark.parametrize("seed", range(3))
def test_contacts_are_the_crossings_of_faces_in_general_position(seed) -> None:
    rng = np.random.default_rng(seed)
    first, second = rng.random((200, 3, 3)), rng.random((200, 3, 3))
    ids_1 = np.arange(600).reshape(200, 3)
    crosses = crossing(first, second, TOL)
    assert crosses.any()
    touch = pair_contacts(first, second, ids_1, ids_1 + 600, TOL)
    assert np.array_equal(touch, crosses)  # in general position, touching is crossing


def _special_pairs(rng: np.random.Generator, n: int) -> tuple[np.ndarray, ...]:
    """Pairs in the configurations the contact test treats apart: random ones, pairs in
    one plane (overlapping or not), pairs sharing a corner (in a plane or not), corners
    and edges lying on the other face.
    """
    first, second = rng.random((n, 3, 3)), rng.random((n, 3, 3))
    ids_1, ids_2 = np.arange(3 * n).reshape(n, 3), np.arange(3 * n, 6 * n).reshape(n, 3)
    kind = np.arange(n) % 5
    flat = kind == 1  # both in the plane z = 0.5
    first[flat, :, 2] = second[flat, :, 2] = 0.5
    shared = kind >= 2  # sharing corner 0
    second[shared, 0] = first[shared, 0]
    ids_2[shared, 0] = ids_1[shared, 0]
    fan = kind == 3  # ... and in one plane
    first[fan, :, 2] = second[fan, :, 2] = 0.25
    on_face = kind == 4  # second's corner 1 on first's face (and corner 0 shared)
    weights = rng.dirichlet(np.ones(3), size=int(on_face.sum()))
    second[on_face, 1] = np.einsum("pk,pkd->pd", weights, first[on_face])
    return first, second, ids_1, ids_2


@pytest.mark.numba
@pytest.mark.parametrize("seed", range(3))
def test_the_compiled_contact_test_agrees_with_the_reference(seed) -> None:
    first, second, ids_1, ids_2 = _special_pairs(np.random.default_rng(seed), 2000)
    reference = pair_contacts(first, second, ids_1, ids_2, TOL)
    kernel = compiled_crossings.pairs_touch(first, second, ids_1, ids_2, TOL)
    assert 0 < reference.sum() < len(reference)
    assert np.array_equal(kernel, reference)


@pytest.mark.numba
def test_both_paths_find_the_same_touching_faces_on_a_real_print_file() -> None:
    mesh = trimesh.load(TEST_DATA / "print_fragment.stl", file_type="stl")
    vertices, faces = np.asarray(mesh.vertices), np.asarray(mesh.faces)
    reference = touching_faces(vertices, faces, TOL, compiled=False)
    kernel = touching_faces(vertices, faces, TOL, compiled=True)
    assert len(reference) > 0  # cut where a clean-up of 27Sk21 (5,210 particles) left some
    assert np.array_equal(kernel, reference)
    subset = np.arange(0, len(faces), 7)
    assert np.array_equal(
        touching_faces(vertices, faces, TOL, subset, compiled=True),
        touching_faces(vertices, faces, TOL, subset, compiled=False),
    )
