"""Sphere packing of meshes (scarlet_spheres.packing): geometry, determinism, caching."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from scarlet.files.cache import ArrayCache
from scarlet.placements import ShapeSpec
from scarlet.shapes.shape import Shape, centred_shape, load_shape
from scarlet_spheres import packing
from scarlet_spheres.packing import (
    SurfaceDistance,
    fibonacci_sphere,
    outer_layer,
    pack_spheres,
    point_triangle_distance,
    sample_inside,
    sphere_packing,
    visible_spheres,
)


@pytest.fixture(scope="module")
def ellipsoid() -> Shape:
    return load_shape(ShapeSpec.of("ellipsoid", {"axes": [4.0, 3.0, 2.0], "subdivisions": 3}))


def _pack(shape: Shape, n: int, rule: str = "surface", seed: int = 7) -> tuple[np.ndarray, ...]:
    return pack_spheres(shape.mesh, n, 10, rule, np.random.default_rng(seed))


def _winding_number(mesh: trimesh.Trimesh, points: np.ndarray) -> np.ndarray:
    """Generalised winding number (Jacobson et al. 2013), brute force over triangles:
    1 inside a closed outward mesh, 0 outside; independent of any ray test.
    """
    tri = np.asarray(mesh.triangles)[None] - points[:, None, None, :]
    a, b, c = tri[:, :, 0], tri[:, :, 1], tri[:, :, 2]
    la, lb, lc = (np.linalg.norm(v, axis=2) for v in (a, b, c))
    det = np.einsum("pfi,pfi->pf", a, np.cross(b, c))
    dots = (
        la * lb * lc
        + np.einsum("pfi,pfi->pf", a, b) * lc
        + np.einsum("pfi,pfi->pf", b, c) * la
        + np.einsum("pfi,pfi->pf", c, a) * lb
    )
    return (2.0 * np.arctan2(det, dots)).sum(axis=1) / (4.0 * np.pi)


def _pair_gaps(centres: np.ndarray, radii: np.ndarray) -> np.ndarray:
    gaps = np.linalg.norm(centres[:, None] - centres[None], axis=2) - radii[:, None] - radii[None]
    return gaps[np.triu_indices(len(radii), 1)]


# ----------------------------------------------------------------- distances


def test_point_triangle_distance_in_each_voronoi_region() -> None:
    a, b, c = np.array([0.0, 0, 0]), np.array([2.0, 0, 0]), np.array([0.0, 2, 0])
    points = np.array(
        [
            [0.5, 0.5, 3.0],  # above the face
            [-1.0, -1.0, 0.0],  # vertex a
            [3.0, -1.0, 1.0],  # vertex b
            [1.0, -2.0, 0.0],  # edge ab
            [2.0, 2.0, 0.0],  # edge bc
            [-3.0, 1.0, 4.0],  # edge ca
        ]
    )
    expected = [3.0, np.sqrt(2), np.sqrt(3), 2.0, np.sqrt(2), 5.0]
    n = len(points)
    got = point_triangle_distance(
        points, np.tile(a, (n, 1)), np.tile(b, (n, 1)), np.tile(c, (n, 1))
    )
    np.testing.assert_allclose(got, expected, rtol=1e-12)


def test_degenerate_triangle_distance_is_distance_to_its_segment() -> None:
    a, b, c = np.array([[0.0, 0, 0]]), np.array([[1.0, 0, 0]]), np.array([[2.0, 0, 0]])
    got = point_triangle_distance(np.array([[1.5, 1.0, 0.0]]), a, b, c)
    np.testing.assert_allclose(got, [1.0], rtol=1e-12)


def _brute_force_distance(mesh: trimesh.Trimesh, points: np.ndarray) -> np.ndarray:
    tri = np.asarray(mesh.triangles)
    pairs_p = np.repeat(points, len(tri), axis=0)
    pairs_t = np.tile(tri, (len(points), 1, 1))
    brute = point_triangle_distance(pairs_p, pairs_t[:, 0], pairs_t[:, 1], pairs_t[:, 2])
    return brute.reshape(len(points), len(tri)).min(axis=1)


def test_surface_distance_equals_brute_force_minimum(ellipsoid: Shape) -> None:
    rng = np.random.default_rng(3)
    mesh = ellipsoid.mesh
    points = np.vstack((sample_inside(mesh, 300, rng), rng.normal(scale=3.0, size=(100, 3))))
    fast = SurfaceDistance(mesh.vertices, mesh.faces)(points)
    np.testing.assert_allclose(fast, _brute_force_distance(mesh, points), rtol=0, atol=1e-12)


def test_surface_distance_on_a_real_mesh_with_mixed_triangle_sizes(menger2_stl) -> None:
    shape = load_shape(ShapeSpec.of(str(menger2_stl)))
    distance = SurfaceDistance(shape.mesh.vertices, shape.mesh.faces)
    assert len(distance.classes) > 1
    rng = np.random.default_rng(4)
    points = np.vstack((sample_inside(shape.mesh, 300, rng), rng.normal(size=(100, 3))))
    expected = _brute_force_distance(shape.mesh, points)
    np.testing.assert_allclose(distance(points), expected, rtol=0, atol=1e-12)


def test_sample_inside_is_inside_and_uniform(ellipsoid: Shape) -> None:
    points = sample_inside(ellipsoid.mesh, 4000, np.random.default_rng(5))
    assert points.shape == (4000, 3)
    assert (_winding_number(ellipsoid.mesh, points[:400]) > 0.5).all()
    # Uniform in the solid: the mean is the centre of mass (origin) within sampling error.
    spread = points.std(axis=0) / np.sqrt(len(points))
    assert (np.abs(points.mean(axis=0)) < 4.0 * spread).all()


def test_fibonacci_sphere_points_are_unit_and_balanced() -> None:
    points = fibonacci_sphere(500)
    np.testing.assert_allclose(np.linalg.norm(points, axis=1), 1.0, rtol=1e-12)
    assert np.abs(points.mean(axis=0)).max() < 5e-3


# ------------------------------------------------------------------- packing


def test_spheres_do_not_overlap_and_stay_inside(ellipsoid: Shape) -> None:
    centres, radii = _pack(ellipsoid, 200)
    assert centres.shape == (200, 3) and (radii > 0).all()
    assert _pair_gaps(centres, radii).min() >= -1e-12
    assert (_winding_number(ellipsoid.mesh, centres) > 0.5).all()
    surface = SurfaceDistance(ellipsoid.mesh.vertices, ellipsoid.mesh.faces)(centres)
    assert (radii <= surface + 1e-12).all()
    # The radius is the distance to the nearest obstacle: each sphere touches the
    # surface or an earlier sphere.
    gaps = np.linalg.norm(centres[:, None] - centres[None], axis=2) - radii[None]
    earlier = np.where(np.tri(len(radii), k=-1, dtype=bool), gaps, np.inf).min(axis=1)
    np.testing.assert_allclose(radii, np.minimum(surface, earlier), rtol=1e-9, atol=1e-12)


def test_one_sphere_in_a_sphere_is_the_inscribed_sphere() -> None:
    shape = load_shape(ShapeSpec.of("sphere", {"subdivisions": 4}))
    centres, radii = _pack(shape, 1)
    mesh = shape.mesh
    inradius = float(np.abs(np.einsum("ij,ij->i", mesh.face_normals, mesh.triangles[:, 0])).min())
    assert radii[0] >= 0.99 * inradius
    assert radii[0] <= inradius + 1e-12
    np.testing.assert_allclose(centres[0], 0.0, atol=1e-12)


def test_volume_fraction_in_unit_interval_and_growing(tmp_path, ellipsoid: Shape) -> None:
    cache = ArrayCache("spheres", root=tmp_path)
    fractions = [
        sphere_packing(ellipsoid, n, 10, "surface", False, cache).volume_fraction
        for n in (10, 60, 300)
    ]
    assert all(0.0 < f < 1.0 for f in fractions)
    assert fractions[0] < fractions[1] < fractions[2]


def test_packing_is_deterministic(ellipsoid: Shape) -> None:
    first = _pack(ellipsoid, 80, seed=11)
    second = _pack(ellipsoid, 80, seed=11)
    np.testing.assert_array_equal(first[0], second[0])
    np.testing.assert_array_equal(first[1], second[1])
    other = _pack(ellipsoid, 80, seed=12)
    assert not np.array_equal(first[1], other[1])


def test_cache_hit_returns_same_arrays_and_changed_option_misses(
    tmp_path, ellipsoid: Shape, monkeypatch: pytest.MonkeyPatch
) -> None:
    cache = ArrayCache("spheres", root=tmp_path)
    first = sphere_packing(ellipsoid, 50, 5, "surface", False, cache)
    assert len(list(cache.folder.glob("*.npz"))) == 1

    def no_packing(*args: object, **kwargs: object) -> None:
        raise AssertionError("the packing was recomputed instead of read from the cache")

    monkeypatch.setattr(packing, "pack_spheres", no_packing)
    again = sphere_packing(ellipsoid, 50, 5, "surface", False, cache)
    np.testing.assert_array_equal(first.centres, again.centres)
    np.testing.assert_array_equal(first.radii, again.radii)
    assert again.volume_fraction == first.volume_fraction
    with pytest.raises(AssertionError, match="recomputed"):
        sphere_packing(ellipsoid, 50, 6, "surface", False, cache)


def test_separate_caches_compute_the_same_packing(tmp_path, ellipsoid: Shape) -> None:
    one = sphere_packing(ellipsoid, 40, 3, "surface", False, ArrayCache("s", root=tmp_path / "a"))
    two = sphere_packing(ellipsoid, 40, 3, "surface", False, ArrayCache("s", root=tmp_path / "b"))
    off = sphere_packing(ellipsoid, 40, 3, "surface", False, ArrayCache("s", root=False))
    for other in (two, off):
        np.testing.assert_array_equal(one.centres, other.centres)
        np.testing.assert_array_equal(one.radii, other.radii)


def test_vertex_rule_pokes_through_large_faces() -> None:
    cube = centred_shape(ShapeSpec.of("cube"), trimesh.creation.box(), "12-triangle cube")
    vertex = _pack(cube, 20, rule="vertex")
    surface = _pack(cube, 20, rule="surface")
    assert not np.allclose(vertex[1], surface[1])
    wall = SurfaceDistance(cube.mesh.vertices, cube.mesh.faces)
    # The first sphere sits at the centre: distance to a corner √3/2 versus to a face 1/2.
    # With the vertex rule it covers the whole cube, so the packing stops there.
    np.testing.assert_allclose(vertex[1], [np.sqrt(3) / 2], rtol=1e-12)
    assert len(surface[1]) == 20
    np.testing.assert_allclose(surface[1][0], 0.5, rtol=1e-12)
    assert (vertex[1] > wall(vertex[0]) + 1e-9).any()
    assert (surface[1] <= wall(surface[0]) + 1e-12).all()


def test_mesh_with_centre_of_mass_outside_is_packed_inside() -> None:
    ring = trimesh.creation.annulus(r_min=0.6, r_max=1.0, height=0.5, sections=48)
    shape = centred_shape(ShapeSpec.of("ring"), ring, "annulus")
    centres, radii = _pack(shape, 60)
    assert (_winding_number(shape.mesh, centres) > 0.5).all()
    wall = SurfaceDistance(shape.mesh.vertices, shape.mesh.faces)(centres)
    assert (radii <= wall + 1e-12).all()
    assert _pair_gaps(centres, radii).min() >= -1e-12


# --------------------------------------------------------------- outer layer


def test_a_sphere_inside_a_closed_shell_is_not_visible() -> None:
    shell = 1.0 * fibonacci_sphere(400)
    centres = np.vstack(([0.0, 0.0, 0.0], shell))
    radii = np.concatenate(([0.5], np.full(len(shell), 0.2)))
    visible = visible_spheres(centres, radii)
    assert not visible[0]
    assert visible[1:].all()


def test_lone_and_side_by_side_spheres_are_visible() -> None:
    centres = np.array([[0.0, 0, 0], [2.0, 0, 0], [4.0, 0, 0], [0.0, 5.0, 0]])
    assert visible_spheres(centres, np.ones(4)).all()


def test_outer_only_keeps_a_subset_of_the_same_packing(tmp_path, ellipsoid: Shape) -> None:
    cache = ArrayCache("spheres", root=tmp_path)
    full = sphere_packing(ellipsoid, 300, 10, "surface", False, cache)
    outer = sphere_packing(ellipsoid, 300, 10, "surface", True, cache)
    assert outer.n_packed == full.n_packed == 300
    assert 0 < len(outer.radii) < len(full.radii)
    mask = outer_layer(full.centres, full.radii)
    np.testing.assert_array_equal(outer.centres, full.centres[mask])
    assert outer.volume_fraction < full.volume_fraction
