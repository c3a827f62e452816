"""Necks of the print export on real 27Sk21 aggregates: the search, crossings, one body."""

from __future__ import annotations

import itertools
import json

import numpy as np
import pytest
import trimesh
from scipy.spatial import ConvexHull

from scarlet.placements import Aggregate
from scarlet.printing import aggregate_necks, export_print
from scarlet.printing.necks import UNIT_BALL
from scarlet.printing.proximity import Surface, TreeCache, crossing_point
from scarlet.printing.target import PrintTarget
from scarlet.shapes.shape import load_shape
from tests.support.paths import TEST_DATA

DATA = TEST_DATA


def _load(name: str) -> tuple[Aggregate, dict]:
    aggregate = Aggregate.load(DATA / name)
    return aggregate, {spec: load_shape(spec, ".") for spec in aggregate.shapes()}


def test_necks_are_those_of_the_previous_patch_search_on_a_real_aggregate() -> None:
    """The first 100 particles of an exact-backend 27Sk21 loose build: the same pairs
    and diameters as the k-d tree patch search this replaced (reference file), the same
    closest points where the surfaces are apart, and, where the simplified surfaces
    cross, one point of the crossing (the old search gave any point pair of it).
    """
    aggregate, shapes = _load("27Sk21_loose_exact_100.json")
    reference = json.loads((DATA / "27Sk21_loose_exact_100_necks.json").read_text())["necks"]
    necks = aggregate_necks(aggregate, shapes)
    assert [[n.i, n.j] for n in necks] == [r["pair"] for r in reference]
    assert len(necks) > len(aggregate.particles)  # proximity adds pairs to the contacts
    assert np.array([n.diameter for n in necks]) == pytest.approx(
        [r["diameter"] for r in reference], rel=1e-12
    )
    apart = [(n, r) for n, r in zip(necks, reference, strict=True) if r["gap"] > 0]
    crossing = [(n, r) for n, r in zip(necks, reference, strict=True) if r["gap"] == 0]
    assert len(apart) > 20 and len(crossing) > 20
    for neck, ref in apart:
        assert neck.a == pytest.approx(ref["a"], abs=1e-9)
        assert neck.b == pytest.approx(ref["b"], abs=1e-9)
    placements = aggregate.placements
    for neck, _ in crossing:
        assert np.array_equal(neck.a, neck.b)
        for k in (neck.i, neck.j):
            place = placements[k]
            frame = (neck.a - place.translation) @ place.rotation / place.scale
            _, distance, _ = trimesh.proximity.closest_point(
                shapes[place.shape].mesh, frame[None, :]
            )
            # On the simplified surface: within its tolerance (f / 10) of the original.
            assert place.scale * distance[0] <= 0.1 * neck.diameter


def test_the_neck_ball_holds_the_unit_ball_and_faces_no_axis_or_diagonal() -> None:
    hull = ConvexHull(UNIT_BALL)
    assert len(hull.simplices) == 20
    assert -hull.equations[:, 3].max() >= 1.0 - 1e-12  # every face at least 1 from the centre
    # Faces along an axis or a cube diagonal keep their cut pieces exactly coplanar in
    # float32, where MeshLab's test flags faces that only share a corner.
    special = np.vstack([np.eye(3), np.array(list(itertools.product([-1, 1], repeat=3)))])
    special /= np.linalg.norm(special, axis=1, keepdims=True)
    assert np.abs(hull.equations[:, :3] @ special.T).max() < np.cos(np.radians(14.0))


def test_crossing_point_is_the_middle_of_the_crossing_segment() -> None:
    flat = np.array([[0.0, 0, 0], [2, 0, 0], [0, 2, 0]])
    upright = np.array([[0.5, 0.5, -1], [0.5, 0.5, 1], [1.5, 0.2, 0]])
    assert crossing_point(flat, upright) == pytest.approx([1.0, 0.35, 0.0])
    assert crossing_point(flat, upright + np.array([0.0, 0, 5])) is None


def test_tree_cache_builds_once_per_scale_and_drops_the_oldest() -> None:
    sphere = trimesh.creation.icosphere(subdivisions=1)  # 80 triangles
    surface = Surface(np.asarray(sphere.vertices), np.asarray(sphere.faces))
    trees = TreeCache(capacity=200)
    first = trees.tree(surface, 1.0, "sphere")
    assert trees.tree(surface, 1.0, "sphere") is first and trees.builds == 1
    trees.tree(surface, 2.0, "sphere")
    trees.tree(surface, 3.0, "sphere")  # 240 triangles held: the scale-1 tree goes
    assert trees.builds == 3
    assert trees.tree(surface, 1.0, "sphere") is not first and trees.builds == 4


@pytest.mark.slow
def test_a_sphere_grown_aggregate_exports_as_one_body(tmp_path) -> None:
    """50 particles of a sphere-backend 27Sk21 loose build (meshes overlap, or leave
    gaps, where only their spheres touched): every recorded contact is bonded, and the
    print is one body.
    """
    aggregate, shapes = _load("27Sk21_loose_spheres_50.json")
    target = PrintTarget()
    report = export_print(aggregate, shapes, tmp_path, target=target)
    assert report.n_bodies == 1, report.reasons
    assert report.watertight and report.overlap_volume > 0
    assert report.n_bonds >= len(aggregate.particles)
    assert report.print["neck_diameter_mm"]["min"] >= target.min_feature_mm
