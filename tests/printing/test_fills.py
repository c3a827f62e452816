"""Fills of the tangles the sliver clean-up leaves (scarlet.printing.cleanup.fills) and
their place in the print surface's making (scarlet.printing.cleanup.surface).
"""

from __future__ import annotations

import manifold3d
import numpy as np
import pytest
import trimesh

from scarlet.printing import tolerances
from scarlet.printing.checks import mesh_checks
from scarlet.printing.cleanup import fills
from scarlet.printing.cleanup import surface as cleanup_surface
from scarlet.printing.cleanup.slivers import remove_slivers


def _ball(centre, radius: float, subdivisions: int = 3) -> manifold3d.Manifold:
    ball = trimesh.creation.icosphere(subdivisions=subdivisions, radius=radius)
    ball.apply_translation(centre)
    return manifold3d.Manifold(
        manifold3d.Mesh(
            vert_properties=ball.vertices.astype(np.float32),
            tri_verts=ball.faces.astype(np.uint32),
        )
    )


def _arrays(solid: manifold3d.Manifold) -> tuple[np.ndarray, np.ndarray]:
    mesh = solid.to_mesh64()
    return np.asarray(mesh.vert_properties)[:, :3], np.asarray(mesh.tri_verts, dtype=np.int64)


def test_clusters_chain_faces_within_reach() -> None:
    # Face centroids at x = 0, 1, 2 (a chain of steps of 1), 10 and 10.5.
    offsets = np.array([0.0, 1.0, 2.0, 10.0, 10.5])
    triangle = np.array([[0.0, 0.0, 0.0], [0.3, 0.0, 0.0], [0.0, 0.3, 0.0]])
    vertices = (triangle[None] + offsets[:, None, None] * [1.0, 0.0, 0.0]).reshape(-1, 3)
    faces = np.arange(15).reshape(5, 3)
    groups = sorted(sorted(g.tolist()) for g in fills.clusters(vertices, faces, 1.01))
    assert groups == [[0, 1, 2], [3, 4]]
    assert len(fills.clusters(vertices, faces, 0.4)) == 5
    assert fills.clusters(vertices, faces[:0], 1.0) == []


def test_a_fill_buries_its_faces_at_least_the_margin_deep() -> None:
    ball = _ball([0.0, 0.0, 0.0], 1.0)
    vertices, faces = _arrays(ball)
    seeds = np.array([0, 1, 2, 200])  # three neighbours and one face far from them
    margin = 0.05
    solids = fills.fill_solids(vertices, faces[seeds], 0.3, margin)
    assert len(solids) == len(fills.clusters(vertices, faces[seeds], 0.3))
    united, added = fills.filled(ball, solids)
    assert 0.0 < added <= sum(s.volume() for s in solids)
    new_vertices, new_faces = _arrays(united)
    assert mesh_checks.surface_defects(new_faces, len(new_vertices)) == (0, 0)
    assert mesh_checks.bodies(new_faces)[0].max() == 0
    # Every point of a seed face lies inside the fill at least the margin deep.
    points = np.vstack([vertices[faces[seeds]].reshape(-1, 3), vertices[faces[seeds]].mean(1)])
    surface = trimesh.Trimesh(new_vertices, new_faces, process=False)
    _, depth, _ = trimesh.proximity.closest_point(surface, points)
    assert depth.min() >= margin * (1.0 - 1e-6)
    assert surface.contains(points).all()


def test_the_print_surface_fills_what_the_clean_up_leaves(monkeypatch) -> None:
    # Two balls united (millimetres): the cut leaves slivers. The first clean-up is made
    # to remove nothing, as where the clean-up is stuck; the fills must take them away.
    feature = 0.4
    union = _ball([0.0, 0.0, 0.0], 2.0) + _ball([2.9, 0.013, 0.021], 2.0)
    vertices, faces = _arrays(union)
    min_area = (tolerances.TOLERANCE_FRACTION * feature) ** 2
    before = mesh_checks.sliver_faces(vertices, faces, tolerances.MIN_ANGLE_DEG, min_area)
    assert len(before) > 0
    calls = []

    def stuck_first(vertices, faces, *args):
        calls.append(len(faces))
        return (vertices, faces) if len(calls) == 1 else remove_slivers(vertices, faces, *args)

    monkeypatch.setattr(cleanup_surface, "remove_slivers", stuck_first)
    surface = cleanup_surface.print_surface(vertices, faces, feature)
    assert len(calls) == 2  # one round of fills was enough
    assert surface.fills == len(fills.clusters(vertices, faces[before], feature))
    out_vertices = surface.vertices.astype(np.float64)
    assert len(mesh_checks.sliver_faces(out_vertices, surface.faces, 1.0, min_area)) == 0
    assert len(surface.touching) == 0
    tol = tolerances.CROSSING_FRACTION * feature
    assert len(mesh_checks.touching_faces(out_vertices, surface.faces, tol)) == 0
    assert len(mesh_checks.self_intersections(out_vertices, surface.faces, tol)) == 0
    assert mesh_checks.surface_defects(surface.faces, len(out_vertices)) == (0, 0)
    filled_volume = trimesh.Trimesh(out_vertices, surface.faces, process=False).volume
    # The fills add material (the clean-up moves the surface by far less).
    assert filled_volume - union.volume() == pytest.approx(surface.fill_volume, rel=0.05)
    assert surface.fill_volume > 0.0


def test_parts_that_touch_are_joined_by_a_fill_unless_bonds_are_off() -> None:
    # Two balls (millimetres), the second resting with a corner on a face of the first:
    # faces that touch with no material between.
    ball = trimesh.creation.icosphere(subdivisions=2, radius=2.0)
    top = int(np.argmax(ball.triangles_center[:, 2]))
    tip = ball.vertices[np.argmin(ball.vertices[:, 2])]
    second = ball.vertices + (ball.triangles_center[top] - tip)
    vertices = np.vstack([ball.vertices, second])
    faces = np.vstack([ball.faces, ball.faces + len(ball.vertices)])
    feature = 0.4
    tol = tolerances.CROSSING_FRACTION * feature
    assert len(mesh_checks.touching_faces(vertices, faces, tol)) > 0
    loose = cleanup_surface.print_surface(vertices, faces, feature, fill=False)
    assert loose.fills == 0 and len(loose.touching) > 0
    assert mesh_checks.bodies(loose.faces)[0].max() == 1  # two bodies, as bond = 0 asks
    joined = cleanup_surface.print_surface(vertices, faces, feature)
    assert joined.fills >= 1 and len(joined.touching) == 0
    assert mesh_checks.bodies(joined.faces)[0].max() == 0
    assert mesh_checks.surface_defects(joined.faces, len(joined.vertices)) == (0, 0)
