"""Exact backend contact: FCL-validated geometry, first contact along rays, no overlap."""

from __future__ import annotations

import fcl
import numpy as np
import pytest
from scipy.spatial import ConvexHull

from scarlet.backend.interface import ContactQuery
from scarlet.backend.registry import get_backend
from scarlet.errors import BackendError, ShapeError
from scarlet.placements import Placement, ShapeSpec
from scarlet.shapes.fcl_geometry import (
    check_convex,
    convex_geometry,
    flatten_faces,
    mesh_geometry,
    oriented_hull,
)
from scarlet.shapes.shape import load_shape
from scarlet_exact.backend import ExactBackend
from tests.support.exact_growth import ELLIPSOID, SPHERE, TOLERANCE, close_pairs, grow, mesh_objects


@pytest.fixture(scope="module")
def backend() -> ExactBackend:
    return ExactBackend()


@pytest.fixture(scope="module")
def sphere(backend: ExactBackend):
    return backend.prepare(load_shape(SPHERE))


def _inradius(shape) -> float:
    """Distance from the centre to the nearest face plane of a convex mesh."""
    return float(-ConvexHull(shape.mesh.vertices).equations[:, 3].max())


def _scene_with(backend: ExactBackend, body, scale: float = 1.0):
    scene = backend.new_scene()
    scene.add(body, Placement(body.shape.spec, scale, np.eye(3), np.zeros(3)))
    return scene


def test_backend_is_registered() -> None:
    assert get_backend("exact") is ExactBackend


def test_head_on_travel_leaves_a_gap_within_the_tolerance(backend, sphere) -> None:
    scene = _scene_with(backend, sphere)
    tol = 1e-4
    contact = scene.first_contact(
        ContactQuery.one(
            sphere, 1.0, np.eye(3), np.array([10.0, 0, 0]), np.array([-1.0, 0, 0]), 20.0, tol
        )
    )
    assert contact is not None and contact.partners == (0,)
    # The mesh has vertices at the ends of its axes: the spheres touch at centre distance 1.
    gap = (10.0 - contact.travel) - 1.0
    assert 0.0 <= gap < tol


@pytest.mark.parametrize("offset", [0.2, 0.55, 0.9])
def test_oblique_impact_matches_the_analytic_contact(backend, sphere, offset) -> None:
    scene = _scene_with(backend, sphere)
    tol = 1e-5
    start = np.array([6.0, offset, 0.0])
    contact = scene.first_contact(
        ContactQuery.one(sphere, 1.0, np.eye(3), start, np.array([-1.0, 0, 0]), 12.0, tol)
    )
    assert contact is not None
    centre = start - np.array([contact.travel, 0, 0])
    # Two inscribed polyhedra touch at a centre distance between twice the inradius and 1.
    low = 2 * _inradius(sphere.shape)
    assert low - tol <= np.linalg.norm(centre) <= 1.0 + tol
    analytic = 6.0 - np.sqrt(1.0 - offset**2)
    assert contact.travel == pytest.approx(analytic, abs=(1.0 - low) / np.sqrt(1 - offset**2) + tol)


def test_a_ray_that_passes_by_is_a_miss(backend, sphere) -> None:
    scene = _scene_with(backend, sphere)
    start = np.array([6.0, 1.0 + 1e-3, 0.0])
    assert (
        scene.first_contact(
            ContactQuery.one(sphere, 1.0, np.eye(3), start, np.array([-1.0, 0, 0]), 12.0, 1e-4)
        )
        is None
    )
    short = scene.first_contact(
        ContactQuery.one(
            sphere, 1.0, np.eye(3), np.array([6.0, 0, 0]), np.array([-1.0, 0, 0]), 4.0, 1e-4
        )
    )
    assert short is None


def test_empty_scene_has_no_contact(backend, sphere) -> None:
    scene = backend.new_scene()
    assert (
        scene.first_contact(
            ContactQuery.one(sphere, 1.0, np.eye(3), np.ones(3), -np.ones(3) / 3**0.5, 5, 1e-4)
        )
        is None
    )
    assert scene.overlapping(sphere, Placement(SPHERE, 1.0, np.eye(3), np.zeros(3)), 0.0) == ()


def test_overlapping_reports_penetration_deeper_than_the_tolerance(backend, sphere) -> None:
    scene = _scene_with(backend, sphere)
    deep = Placement(SPHERE, 1.0, np.eye(3), [0.9, 0, 0])
    apart = Placement(SPHERE, 1.0, np.eye(3), [1.001, 0, 0])
    assert scene.overlapping(sphere, deep, 0.01) == (0,)
    assert scene.overlapping(sphere, deep, 0.2) == ()
    assert scene.overlapping(sphere, apart, 0.0) == ()


def _assert_no_interpenetration(backend, aggregate, shapes) -> None:
    """Every pair whose bounding spheres meet is checked twice: the exact meshes with
    FCL collide (triangle tests) and the backend's own parts with FCL collide.
    """
    meshes = mesh_objects(aggregate, shapes)
    bodies = {spec: backend.prepare(shape) for spec, shape in shapes.items()}
    pairs = close_pairs(aggregate, shapes)
    assert pairs
    for i, j in pairs:
        assert fcl.collide(meshes[i], meshes[j]) == 0, f"meshes {i} and {j} intersect"
    unit = 1.0
    for i, j in pairs:
        a, b = aggregate.placements[i], aggregate.placements[j]
        for part_a in bodies[a.shape].build(a.scale / unit):
            obj_a = fcl.CollisionObject(part_a.geometry, fcl.Transform(a.rotation, a.translation))
            for part_b in bodies[b.shape].build(b.scale / unit):
                obj_b = fcl.CollisionObject(
                    part_b.geometry, fcl.Transform(b.rotation, b.translation)
                )
                assert fcl.collide(obj_a, obj_b) == 0, f"parts of {i} and {j} intersect"


def _assert_contacts_within_tolerance(aggregate, shapes, meshes, backend) -> None:
    for k, placement in enumerate(aggregate.particles, start=1):
        assert placement.contacts, f"particle {k} records no contact"
        tolerance = TOLERANCE * placement.scale * shapes[placement.shape].feret
        gaps = [fcl.distance(meshes[k], meshes[c]) for c in placement.contacts]
        assert min(gaps) >= 0.0
        if all(
            backend.prepare(shapes[aggregate.placements[c].shape]).shape.convex
            for c in placement.contacts
        ):
            # Convex partners: the part is the mesh's hull, so the mesh gap is the gap.
            assert min(gaps) < tolerance


def test_ellipsoids_on_a_sphere_never_interpenetrate(backend, sphere) -> None:
    particle = backend.prepare(load_shape(ELLIPSOID))
    scene = backend.new_scene()
    aggregate = grow(scene, (sphere, 3.0), particle, 40, seed=5, scales=(0.4, 0.8))
    shapes = {SPHERE: sphere.shape, ELLIPSOID: particle.shape}
    _assert_no_interpenetration(backend, aggregate, shapes)
    _assert_contacts_within_tolerance(aggregate, shapes, mesh_objects(aggregate, shapes), backend)
    for k, placement in enumerate(aggregate.particles, start=1):
        others = [i for i in scene.overlapping(particle, placement, 0.0) if i != k]
        assert others == []


@pytest.mark.parametrize("decomposition", ["coacd", "none"])
def test_l_shaped_core_coated_without_interpenetration(l_shape_stl, decomposition) -> None:
    backend = ExactBackend({"decomposition": decomposition})
    core_shape = load_shape(ShapeSpec.of(str(l_shape_stl)))
    core = backend.prepare(core_shape)
    particle = backend.prepare(load_shape(ELLIPSOID))
    scene = backend.new_scene()
    aggregate = grow(scene, (core, 1.0), particle, 30, seed=11, scales=(0.6, 1.2))
    shapes = {core_shape.spec: core_shape, ELLIPSOID: particle.shape}
    _assert_no_interpenetration(backend, aggregate, shapes)
    meshes = mesh_objects(aggregate, shapes)
    _assert_contacts_within_tolerance(aggregate, shapes, meshes, backend)


def test_scanned_particle_core_coated_without_interpenetration(particle_stl) -> None:
    backend = ExactBackend({"decomposition": "none"})
    core_shape = load_shape(ShapeSpec.of(str(particle_stl)))
    core = backend.prepare(core_shape)
    particle = backend.prepare(load_shape(ELLIPSOID))
    scene = backend.new_scene()
    scale = 10.0 / core_shape.feret
    aggregate = grow(scene, (core, scale), particle, 30, seed=3, scales=(0.8, 1.6))
    shapes = {core_shape.spec: core_shape, ELLIPSOID: particle.shape}
    _assert_no_interpenetration(backend, aggregate, shapes)
    _assert_contacts_within_tolerance(aggregate, shapes, mesh_objects(aggregate, shapes), backend)


@pytest.mark.slow
def test_scanned_particle_core_with_convex_parts(particle_stl) -> None:
    backend = ExactBackend()
    core_shape = load_shape(ShapeSpec.of(str(particle_stl)))
    core = backend.prepare(core_shape)
    particle = backend.prepare(load_shape(ELLIPSOID))
    scene = backend.new_scene()
    aggregate = grow(
        scene, (core, 10.0 / core_shape.feret), particle, 30, seed=3, scales=(0.8, 1.6)
    )
    shapes = {core_shape.spec: core_shape, ELLIPSOID: particle.shape}
    _assert_no_interpenetration(backend, aggregate, shapes)


def test_same_queries_give_the_same_aggregate(backend, sphere) -> None:
    particle = backend.prepare(load_shape(ELLIPSOID))
    first = grow(backend.new_scene(), (sphere, 3.0), particle, 10, seed=2)
    second = grow(backend.new_scene(), (sphere, 3.0), particle, 10, seed=2)
    assert first.to_json() == second.to_json()


def test_start_inside_the_aggregate_is_an_error(backend, sphere) -> None:
    scene = _scene_with(backend, sphere)
    with pytest.raises(BackendError, match="overlaps the aggregate"):
        scene.first_contact(
            ContactQuery.one(
                sphere, 1.0, np.eye(3), np.array([0.5, 0, 0]), np.array([1.0, 0, 0]), 5, 1e-4
            )
        )


# ---------------------------------------------------------------- geometry validation
_GOOD_VERTICES, _GOOD_TRIANGLES, _ = oriented_hull(
    np.random.default_rng(0).normal(size=(30, 3)), "random points"
)


def test_valid_convex_geometry_is_built() -> None:
    geometry = convex_geometry(_GOOD_VERTICES, flatten_faces(_GOOD_TRIANGLES), "good")
    assert isinstance(geometry, fcl.Convex)
    assert geometry.num_faces == len(_GOOD_TRIANGLES)


@pytest.mark.parametrize(
    ("vertices", "faces", "message"),
    [
        ("nan", "flat", "NaN or infinite"),
        ("good", "out_of_range", "out of range"),
        ("good", "unflattened", "flattened"),
        ("empty", "flat", "vertices"),
        ("good", "empty", "non-empty"),
        ("good", "quads", "triangle"),
        ("flat", "flat", "no volume"),
        ("good", "inverted", "no volume"),
        ("good", "floats", "integers"),
    ],
)
def test_malformed_convex_input_never_reaches_fcl(vertices, faces, message) -> None:
    v = {
        "good": _GOOD_VERTICES,
        "nan": np.where(np.arange(len(_GOOD_VERTICES))[:, None] == 2, np.nan, _GOOD_VERTICES),
        "empty": np.empty((0, 3)),
        "flat": _GOOD_VERTICES * np.array([1.0, 1.0, 0.0]),
    }[vertices]
    flat = flatten_faces(_GOOD_TRIANGLES)
    f = {
        "flat": flat,
        "out_of_range": np.where(np.arange(len(flat)) == 5, 99, flat),
        "unflattened": _GOOD_TRIANGLES,
        "empty": np.empty(0, dtype=np.int64),
        "quads": np.concatenate([[4, 0, 1, 2, 3], flat[:-1]]),
        "inverted": flatten_faces(_GOOD_TRIANGLES[:, ::-1]),
        "floats": flat.astype(float),
    }[faces]
    with pytest.raises(ShapeError, match=message):
        check_convex(v, f, "test part")
    with pytest.raises(ShapeError, match="test part"):
        convex_geometry(v, f, "test part")


@pytest.mark.parametrize(
    ("vertices", "triangles", "message"),
    [
        (np.full((4, 3), np.inf), [[0, 1, 2]], "NaN or infinite"),
        (np.eye(3), [[0, 1, 3]], "out of range"),
        (np.eye(3), [0, 1, 2], r"\(M, 3\)"),
        (np.empty((0, 3)), np.empty((0, 3), dtype=int), "vertices"),
        (np.zeros((3, 3)), [[0, 1, 2]], "no area"),
        (np.eye(3)[:, :2], [[0, 1, 2]], r"\(N, 3\)"),
    ],
)
def test_malformed_meshes_never_reach_fcl(vertices, triangles, message) -> None:
    with pytest.raises(ShapeError, match=message):
        mesh_geometry(np.asarray(vertices, dtype=float), np.asarray(triangles), "test mesh")


def test_coplanar_points_have_no_hull() -> None:
    points = np.random.default_rng(0).normal(size=(20, 3)) * np.array([1.0, 1.0, 0.0])
    with pytest.raises(ShapeError, match="coplanar"):
        oriented_hull(points, "flat cloud")
