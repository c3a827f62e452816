"""Shapes: loading and validating mesh files, built-in shapes, and their geometric facts."""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

import manifold3d
import numpy as np
import pytest
import trimesh
from scipy.spatial import ConvexHull
from scipy.spatial.distance import pdist

from scarlet.errors import ConfigError, ShapeError
from scarlet.placements import ShapeSpec
from scarlet.shapes.builtin import builtin_mesh
from scarlet.shapes.repair import closed_mesh
from scarlet.shapes.shape import builtin_names, feret_diameter, load_shape, shape_report


def builtin(name: str, **params: object):
    return load_shape(ShapeSpec.of(name, params))


def assert_closed_and_centred(shape) -> None:
    mesh = shape.mesh
    assert mesh.is_watertight
    assert mesh.is_winding_consistent
    assert shape.volume > 0
    size = shape.feret
    assert np.allclose(mesh.center_mass, 0.0, atol=1e-9 * size)


# ---------------------------------------------------------------- real data


@pytest.fixture
def real_stls(l_shape_stl: Path, particle_stl: Path, menger2_stl: Path) -> list[Path]:
    return [l_shape_stl, particle_stl, menger2_stl]


def test_the_shipped_shapes_carry_the_original_licence(l_shape_stl: Path) -> None:
    licence = (l_shape_stl.parent / "LICENSE-SCARLET.txt").read_text(encoding="utf-8")
    assert "BSD" in licence or "Redistribution" in licence


def test_every_real_stl_loads_closed_and_centred(real_stls: list[Path]) -> None:
    for path in real_stls:
        assert path.read_bytes()[:5] != b"solid"  # shipped as binary STL
        shape = load_shape(ShapeSpec.of(path.name), path.parent)
        assert_closed_and_centred(shape)
        assert shape.source == str(path.resolve())
        report = shape_report(shape)
        assert report["closed"] is True
        assert 0 < report["convexity"] <= 1 + 1e-9


def test_menger_stl_fills_20_27ths_squared_of_its_cube(menger2_stl: Path) -> None:
    shape = load_shape(ShapeSpec.of(str(menger2_stl)))
    # The file stores a unit cube standing on a corner (float32 coordinates).
    assert shape.hull_volume == pytest.approx(1.0, rel=1e-5)
    assert shape.volume / shape.hull_volume == pytest.approx((20 / 27) ** 2, rel=2e-5)
    assert shape.feret == pytest.approx(math.sqrt(3), rel=1e-6)
    assert shape.axes == pytest.approx((1.0, 1.0, 1.0), rel=1e-4)


def test_stl_with_round_off_gaps_is_closed_by_merging(particle_stl: Path) -> None:
    # As trimesh loads it the scanned particle is open; merging vertices closes it.
    raw = trimesh.load_mesh(particle_stl)
    assert not raw.is_watertight
    shape = load_shape(ShapeSpec.of(str(particle_stl)))
    assert any("merged" in note for note in shape.notes)


def test_missing_triangles_are_filled(tmp_path: Path) -> None:
    # An STL sphere that lost 4 separate triangles (as the study's sphere.stl did).
    mesh = trimesh.creation.icosphere(subdivisions=3, radius=5.0)
    mesh.update_faces(np.setdiff1d(np.arange(len(mesh.faces)), [0, 200, 400, 600]))
    path = tmp_path / "holed_sphere.stl"
    mesh.export(path)
    sphere = load_shape(ShapeSpec.of(str(path)))
    assert any("filled 4 missing triangles" in note for note in sphere.notes)
    full = trimesh.creation.icosphere(subdivisions=3, radius=5.0)
    assert sphere.volume == pytest.approx(full.volume, rel=1e-6)  # float32 STL


def test_scanned_particle_is_one_non_convex_body(particle_stl: Path) -> None:
    shape = load_shape(ShapeSpec.of(str(particle_stl)))
    report = shape_report(shape)
    assert report["n_bodies"] == 1
    assert not report["convex"]
    assert 0.5 < report["convexity"] < 0.8
    assert report["axes"][0] <= report["feret"] + 1e-9


def test_nearly_touching_bodies_are_fused(l_shape_stl: Path) -> None:
    # L_shaped.stl: 8 bodies at most 0.008 apart at a maximum length of 12 (< 1e-3).
    shape = load_shape(ShapeSpec.of(str(l_shape_stl)))
    assert shape.n_bodies == 1 and shape.mesh.is_watertight and shape.mesh.volume > 0
    assert any("fused 8 bodies" in note for note in shape_report(shape)["repairs"])
    assert shape.feret == pytest.approx(12.0, rel=1e-3)


def _open_edge_count(path: Path) -> int:
    mesh = trimesh.load_mesh(path)
    mesh.merge_vertices()
    _, counts = np.unique(np.sort(mesh.edges, axis=1), axis=0, return_counts=True)
    return int((counts == 1).sum())


def test_open_mesh_is_refused_with_the_open_edge_count(open_stl: Path) -> None:
    with pytest.raises(ShapeError) as info:
        load_shape(ShapeSpec.of(open_stl.name), open_stl.parent)
    message = str(info.value)
    assert open_stl.name in message
    assert f"{_open_edge_count(open_stl)} open edges" in message
    assert "repair = true" in message


def test_open_mesh_with_repair_loads_closed(open_stl: Path) -> None:
    shape = load_shape(ShapeSpec.of(open_stl.name, {"repair": True}), open_stl.parent)
    assert_closed_and_centred(shape)
    assert any(note.startswith("repair:") for note in shape.notes)
    # The cap is closed by a patch over the hole: more volume than the open shell.
    raw = trimesh.load_mesh(open_stl)
    assert abs(raw.volume) < shape.volume < 4 / 3 * math.pi


# ---------------------------------------------------------------- built-in shapes


def test_builtin_names() -> None:
    assert builtin_names() == ["sphere", "ellipsoid", "cube", "menger", "fine_ash", "coarse_ash"]


def test_sphere_volume_diameter_and_centre() -> None:
    shape = builtin("sphere")
    assert_closed_and_centred(shape)
    assert shape.feret == pytest.approx(1.0, abs=1e-12)
    assert shape.volume < math.pi / 6
    # The default icosphere (4 subdivisions) is inscribed: 0.22 % below the smooth volume.
    assert shape.volume == pytest.approx(math.pi / 6, rel=2.5e-3)
    assert shape.axes == pytest.approx((1.0, 1.0, 1.0), rel=1e-3)
    assert shape.convex


def test_two_touching_spheres_have_porosity_one_fifth() -> None:
    vertices = builtin("sphere").mesh.vertices
    shift = np.array([0.5, 0.0, 0.0])
    pair = np.vstack([vertices - shift, vertices + shift])
    porosity = 1 - 2 * builtin("sphere").volume / ConvexHull(pair).volume
    assert porosity == pytest.approx(0.2, abs=0.002)


def test_sphere_subdivisions_trade_triangles_for_volume_error() -> None:
    errors = []
    for level in (3, 4, 5):
        shape = builtin("sphere", subdivisions=level)
        assert len(shape.mesh.faces) == 20 * 4**level
        errors.append(1 - shape.volume / (math.pi / 6))
    assert errors[0] > errors[1] > errors[2] > 0
    assert errors[1] / errors[2] == pytest.approx(4.0, rel=0.05)


def test_ellipsoid_volume_feret_and_axes_are_analytic() -> None:
    shape = builtin("ellipsoid", axes=[3.0, 2.0, 1.0])
    assert_closed_and_centred(shape)
    assert shape.volume == pytest.approx(math.pi / 6 * 6.0, rel=2.5e-3)
    assert shape.feret == pytest.approx(3.0, abs=1e-12)
    assert shape.axes == pytest.approx((3.0, 2.0, 1.0), rel=1e-12)
    assert shape.equivalent_diameter == pytest.approx(6.0 ** (1 / 3), rel=1e-12)


def test_ellipsoid_by_length_elongation_flatness_equals_by_axes() -> None:
    by_ratios = builtin("ellipsoid", L=4.0, e=0.5, f=0.25)
    by_axes = builtin("ellipsoid", axes=[4.0, 2.0, 0.5])
    np.testing.assert_allclose(by_ratios.mesh.vertices, by_axes.mesh.vertices, atol=1e-14)
    np.testing.assert_array_equal(by_ratios.mesh.faces, by_axes.mesh.faces)


def test_ellipsoid_axes_in_any_order_are_sorted() -> None:
    shuffled = builtin("ellipsoid", axes=[1.0, 3.0, 2.0])
    ordered = builtin("ellipsoid", axes=[3.0, 2.0, 1.0])
    assert shuffled.digest == ordered.digest
    assert np.ptp(shuffled.mesh.vertices, axis=0) == pytest.approx([3.0, 2.0, 1.0])


def test_ash_ellipsoids() -> None:
    fine, coarse = builtin("fine_ash"), builtin("coarse_ash")
    assert fine.axes == pytest.approx((28.9, 24.0, 11.1), rel=1e-12)
    assert coarse.axes == pytest.approx((158.0, 138.7, 116.4), rel=1e-12)
    assert fine.feret == pytest.approx(28.9, rel=1e-12)
    assert coarse.volume == pytest.approx(math.pi / 6 * 158.0 * 138.7 * 116.4, rel=2.5e-3)


def test_cube() -> None:
    shape = builtin("cube")
    assert_closed_and_centred(shape)
    assert shape.volume == pytest.approx(1.0, rel=1e-14)
    assert shape.feret == pytest.approx(math.sqrt(3.0), rel=1e-14)
    assert shape.axes == pytest.approx((1.0, 1.0, 1.0), rel=1e-9)
    assert shape.convex


@pytest.mark.parametrize("level", [0, 1, 2, 3])
def test_menger_sponge_is_exact_and_manifold(level: int) -> None:
    shape = builtin("menger", level=level)
    assert_closed_and_centred(shape)
    assert shape.volume == pytest.approx((20 / 27) ** level, rel=1e-12)
    assert shape.hull_volume == pytest.approx(1.0, rel=1e-12)
    assert shape.feret == pytest.approx(math.sqrt(3.0), rel=1e-12)
    assert shape.axes == pytest.approx((1.0, 1.0, 1.0), rel=1e-9)
    assert shape.convex == (level == 0)
    mesh = shape.mesh
    solid = manifold3d.Manifold(
        manifold3d.Mesh64(
            vert_properties=np.ascontiguousarray(mesh.vertices, dtype=np.float64),
            tri_verts=np.ascontiguousarray(mesh.faces, dtype=np.uint64),
        )
    )
    assert solid.status() == manifold3d.Error.NoError
    assert solid.volume() == pytest.approx((20 / 27) ** level, rel=1e-12)


def test_builtin_meshes_are_deterministic() -> None:
    for name, params in [
        ("sphere", {}),
        ("ellipsoid", {"axes": [3, 2, 1]}),
        ("menger", {"level": 2}),
    ]:
        first, second = builtin_mesh(name, params), builtin_mesh(name, params)
        np.testing.assert_array_equal(first.vertices, second.vertices)
        np.testing.assert_array_equal(first.faces, second.faces)


@pytest.mark.parametrize(
    ("name", "params", "needle"),
    [
        ("ellipsoid", {"axes": [1.0, -2.0, 0.5]}, "'axes'"),
        ("ellipsoid", {"axes": [1.0, 0.0, 0.5]}, "'axes'"),
        ("ellipsoid", {"axes": [1.0, 2.0]}, "'axes'"),
        ("ellipsoid", {"axes": [1.0, float("nan"), 2.0]}, "'axes'"),
        ("ellipsoid", {"axes": "1 2 3"}, "'axes'"),
        ("ellipsoid", {"L": 2.0, "e": 1.5, "f": 0.5}, "'e'"),
        ("ellipsoid", {"L": 2.0, "e": 0.5, "f": 0.0}, "'f'"),
        ("ellipsoid", {"L": -2.0, "e": 0.5, "f": 0.5}, "'L'"),
        ("ellipsoid", {"L": 2.0, "e": 0.5}, "'f'"),
        ("ellipsoid", {}, "'axes'"),
        ("ellipsoid", {"axes": [3, 2, 1], "L": 3}, "not both"),
        ("ellipsoid", {"axes": [3, 2, 1], "colour": "red"}, "'colour'"),
        ("menger", {}, "'level'"),
        ("menger", {"level": -1}, "'level'"),
        ("menger", {"level": 2.5}, "'level'"),
        ("menger", {"level": True}, "'level'"),
        ("menger", {"level": 99}, "'level'"),
        ("sphere", {"subdivisions": 0}, "'subdivisions'"),
        ("sphere", {"radius": 2}, "'radius'"),
        ("cube", {"level": 1}, "'level'"),
    ],
)
def test_bad_builtin_parameters_are_named(name: str, params: dict, needle: str) -> None:
    with pytest.raises(ConfigError) as info:
        load_shape(ShapeSpec.of(name, params))
    assert needle in str(info.value)
    assert name in str(info.value)


def test_unknown_builtin_name_is_a_shape_error_naming_it(tmp_path: Path) -> None:
    with pytest.raises(ShapeError) as info:
        load_shape(ShapeSpec.of("dodecahedron"), tmp_path)
    assert "'dodecahedron'" in str(info.value)
    assert "sphere" in str(info.value)


# ---------------------------------------------------------------- Feret diameter


def test_feret_diameter_matches_brute_force() -> None:
    rng = np.random.default_rng(7)
    for n in (2, 3, 17, 500, 3000):
        stretched = rng.normal(size=(n, 3)) * [5.0, 1.0, 0.1] + rng.normal(size=3) * 50
        on_sphere = rng.normal(size=(n, 3))
        on_sphere /= np.linalg.norm(on_sphere, axis=1)[:, None]
        for points in (stretched, on_sphere):
            assert feret_diameter(points) == pytest.approx(pdist(points).max(), rel=1e-12)


def test_feret_diameter_of_degenerate_point_sets() -> None:
    assert feret_diameter(np.zeros((0, 3))) == 0.0
    assert feret_diameter(np.ones((1, 3))) == 0.0
    assert feret_diameter(np.ones((5, 3))) == 0.0
    assert feret_diameter(np.array([[0, 0, 0], [3.0, 4.0, 0]])) == pytest.approx(5.0)


# ---------------------------------------------------------------- files, formats, repair


def write_ascii_stl(path: Path, triangles: np.ndarray) -> None:
    lines = ["solid test"]
    for tri in triangles:
        lines += ["facet normal 0 0 0", "outer loop"]
        lines += [f"vertex {x} {y} {z}" for x, y, z in tri]
        lines += ["endloop", "endfacet"]
    path.write_text("\n".join([*lines, "endsolid test"]) + "\n")


@pytest.fixture(scope="module")
def ball() -> trimesh.Trimesh:
    return trimesh.creation.icosphere(subdivisions=3, radius=2.0)


@pytest.mark.parametrize("file_type", ["stl", "stl_ascii", "obj", "ply", "off", "glb"])
def test_every_supported_format_loads(
    tmp_path: Path, ball: trimesh.Trimesh, file_type: str
) -> None:
    suffix = "stl" if file_type.startswith("stl") else file_type
    path = tmp_path / f"ball.{suffix}"
    data = ball.export(file_type=file_type)
    path.write_bytes(data.encode() if isinstance(data, str) else data)
    shape = load_shape(ShapeSpec.of(path.name), tmp_path)
    assert_closed_and_centred(shape)
    assert shape.volume == pytest.approx(ball.volume, rel=1e-6)


def test_relative_paths_are_resolved_against_base_dir(tmp_path: Path, ball) -> None:
    (tmp_path / "shapes").mkdir()
    ball.export(tmp_path / "shapes" / "ball.stl")
    shape = load_shape(ShapeSpec.of("shapes/ball.stl"), tmp_path)
    assert shape.source == str((tmp_path / "shapes" / "ball.stl").resolve())


def test_loading_is_memoised_until_the_file_changes(tmp_path: Path, ball) -> None:
    path = tmp_path / "ball.stl"
    ball.export(path)
    spec = ShapeSpec.of(str(path))
    first = load_shape(spec)
    assert load_shape(spec) is first
    assert builtin("menger", level=2) is builtin("menger", level=2)
    bigger = ball.copy()
    bigger.apply_scale(2.0)
    bigger.export(path)
    stat = path.stat()
    os.utime(path, ns=(stat.st_atime_ns, stat.st_mtime_ns + 10**9))
    second = load_shape(spec)
    assert second is not first
    assert second.volume == pytest.approx(8 * first.volume, rel=1e-9)


def test_round_off_gaps_are_merged(tmp_path: Path, ball) -> None:
    rng = np.random.default_rng(3)
    soup = ball.vertices[ball.faces] + rng.uniform(-1e-7, 1e-7, size=(len(ball.faces), 3, 3))
    write_ascii_stl(tmp_path / "gappy.stl", soup)
    shape = load_shape(ShapeSpec.of("gappy.stl"), tmp_path)
    assert_closed_and_centred(shape)
    assert len(shape.mesh.vertices) == len(ball.vertices)
    assert any("merged" in note for note in shape.notes)


def test_wrong_windings_are_fixed(tmp_path: Path, ball) -> None:
    faces = ball.faces.copy()
    faces[::3] = faces[::3, ::-1]
    trimesh.Trimesh(ball.vertices, faces, process=False).export(tmp_path / "mixed.stl")
    inverted = ball.copy()
    inverted.invert()
    inverted.export(tmp_path / "inverted.stl")
    for name in ("mixed.stl", "inverted.stl"):
        shape = load_shape(ShapeSpec.of(name), tmp_path)
        assert_closed_and_centred(shape)
        assert shape.volume == pytest.approx(ball.volume, rel=1e-6)  # float32 in STL
        assert any("re-wound" in note for note in shape.notes)


def test_a_missing_triangle_is_filled_but_a_bigger_hole_needs_repair(tmp_path: Path, ball) -> None:
    trimesh.Trimesh(ball.vertices, ball.faces[1:], process=False).export(tmp_path / "one.stl")
    shape = load_shape(ShapeSpec.of("one.stl"), tmp_path)
    assert shape.volume == pytest.approx(ball.volume, rel=1e-6)  # float32 in STL
    # Two neighbouring triangles missing leave a four-edge hole.
    neighbours = ball.face_adjacency[0]
    kept = np.setdiff1d(np.arange(len(ball.faces)), neighbours)
    trimesh.Trimesh(ball.vertices, ball.faces[kept], process=False).export(tmp_path / "two.stl")
    with pytest.raises(ShapeError, match=r"two\.stl.*4 open edges.*repair = true"):
        load_shape(ShapeSpec.of("two.stl"), tmp_path)
    repaired = load_shape(ShapeSpec.of("two.stl", {"repair": True}), tmp_path)
    assert_closed_and_centred(repaired)
    assert repaired.volume == pytest.approx(ball.volume, rel=1e-2)


def test_pieces_of_one_surface_in_several_objects_are_joined(tmp_path: Path, ball) -> None:
    half = len(ball.faces) // 2
    parts = [
        ball.submesh([np.arange(half)], append=True),
        ball.submesh([np.arange(half, len(ball.faces))], append=True),
    ]
    trimesh.Scene(parts).export(tmp_path / "halves.glb")
    assert len(trimesh.load_scene(tmp_path / "halves.glb").geometry) == 2
    trimesh.Scene(parts).export(tmp_path / "halves.obj")
    for suffix in ("obj", "glb"):
        shape = load_shape(ShapeSpec.of(f"halves.{suffix}"), tmp_path)
        assert shape.n_bodies == 1
        assert shape.volume == pytest.approx(ball.volume, rel=1e-6)


def test_far_apart_bodies_and_overlapping_ones_are_refused(tmp_path: Path) -> None:
    left, right = trimesh.creation.box(), trimesh.creation.box()
    right.apply_translation([3.0, 0.0, 0.0])
    trimesh.Scene([left, right]).export(tmp_path / "apart.glb")
    with pytest.raises(ShapeError, match=r"apart\.glb: the mesh is 2 separate bodies.*gap of 2"):
        load_shape(ShapeSpec.of("apart.glb"), tmp_path)
    near = trimesh.creation.box()
    near.apply_translation([1.001, 0.0, 0.0])  # 0.001 apart at a maximum length of 3
    trimesh.Scene([left, near]).export(tmp_path / "near.glb")
    fused = load_shape(ShapeSpec.of("near.glb"), tmp_path)
    assert fused.n_bodies == 1 and fused.volume == pytest.approx(2.0, rel=1e-3)
    overlapping = trimesh.creation.box()
    overlapping.apply_translation([0.5, 0.0, 0.0])
    trimesh.Scene([left, overlapping]).export(tmp_path / "overlap.glb")
    with pytest.raises(ShapeError, match=r"overlap\.glb.*2 separate bodies that overlap"):
        load_shape(ShapeSpec.of("overlap.glb"), tmp_path)


def test_edge_touching_bodies_are_refused_as_non_manifold(tmp_path: Path) -> None:
    left, diagonal = trimesh.creation.box(), trimesh.creation.box()
    diagonal.apply_translation([1.0, 1.0, 0.0])
    trimesh.util.concatenate([left, diagonal]).export(tmp_path / "touch.stl")
    with pytest.raises(ShapeError, match=r"touch\.stl.*1 non-manifold edge"):
        load_shape(ShapeSpec.of("touch.stl"), tmp_path)


def test_one_sided_surface_is_refused() -> None:
    # The six-vertex triangulation of the real projective plane: closed but one-sided.
    faces = np.array(
        [(0, 1, 2), (0, 2, 3), (0, 3, 4), (0, 4, 5), (0, 5, 1),
         (1, 2, 4), (2, 3, 5), (3, 4, 1), (4, 5, 2), (5, 1, 3)]
    )  # fmt: skip
    vertices = np.random.default_rng(0).normal(size=(6, 3))
    with pytest.raises(ShapeError, match=r"rp2.*one-sided"):
        closed_mesh(vertices, faces, "rp2")


def test_shape_report_is_complete_and_json_ready() -> None:
    report = shape_report(builtin("menger", level=1))
    assert json.loads(json.dumps(report)) == report
    assert report["source"] == "built-in menger(level=1)"
    assert report["closed"] is True
    assert report["n_faces"] == len(builtin("menger", level=1).mesh.faces)
    assert report["volume"] == pytest.approx(20 / 27, rel=1e-12)
    assert report["hull_volume"] == pytest.approx(1.0, rel=1e-12)
    assert report["convexity"] == pytest.approx(20 / 27, rel=1e-12)
    assert report["convex"] is False
    assert report["feret"] == pytest.approx(math.sqrt(3))
    assert report["axes"] == pytest.approx([1.0, 1.0, 1.0])
    assert report["equivalent_diameter"] == pytest.approx(1.0)
    assert report["volume_equivalent_diameter"] == pytest.approx((6 * 20 / 27 / math.pi) ** (1 / 3))
    assert report["repairs"] == []


# ---------------------------------------------------------------- bad files


def test_empty_file(tmp_path: Path) -> None:
    (tmp_path / "empty.stl").write_bytes(b"")
    with pytest.raises(ShapeError, match=r"empty\.stl: the file is empty"):
        load_shape(ShapeSpec.of("empty.stl"), tmp_path)


@pytest.mark.parametrize("bad", ["nan", "inf", "-inf"])
def test_non_finite_vertices(tmp_path: Path, bad: str) -> None:
    path = tmp_path / f"{bad}.stl"
    path.write_text(
        "solid x\nfacet normal 0 0 1\nouter loop\n"
        f"vertex 0 0 0\nvertex 1 0 {bad}\nvertex 0 1 0\n"
        "endloop\nendfacet\nendsolid x\n"
    )
    with pytest.raises(ShapeError, match=rf"{bad}\.stl: 1 of 3 vertices have NaN or infinite"):
        load_shape(ShapeSpec.of(path.name), tmp_path)


@pytest.mark.parametrize("suffix", ["stl", "obj", "ply", "off", "glb"])
def test_garbage_bytes(tmp_path: Path, suffix: str) -> None:
    path = tmp_path / f"garbage.{suffix}"
    path.write_bytes(np.random.default_rng(1).integers(0, 256, 4000, dtype=np.uint8).tobytes())
    with pytest.raises(ShapeError, match=rf"garbage\.{suffix}"):
        load_shape(ShapeSpec.of(path.name), tmp_path)


def test_truncated_binary_stl(tmp_path: Path, ball) -> None:
    data = ball.export(file_type="stl")
    (tmp_path / "cut.stl").write_bytes(data[: len(data) // 2])
    with pytest.raises(ShapeError, match=r"cut\.stl"):
        load_shape(ShapeSpec.of("cut.stl"), tmp_path)


def test_unknown_extension(tmp_path: Path) -> None:
    (tmp_path / "shape.xyz").write_text("0 0 0\n")
    with pytest.raises(ShapeError, match=r"shape\.xyz: unsupported mesh format '\.xyz'"):
        load_shape(ShapeSpec.of("shape.xyz"), tmp_path)


def test_nonexistent_file(tmp_path: Path) -> None:
    with pytest.raises(ShapeError, match=r"missing\.stl: no such shape file"):
        load_shape(ShapeSpec.of("missing.stl"), tmp_path)


def test_a_folder_is_not_a_shape_file(tmp_path: Path) -> None:
    (tmp_path / "folder.stl").mkdir()
    with pytest.raises(ShapeError, match=r"folder\.stl: is not a file"):
        load_shape(ShapeSpec.of("folder.stl"), tmp_path)


def test_points_only_file(tmp_path: Path, ball) -> None:
    trimesh.PointCloud(ball.vertices).export(tmp_path / "points.ply")
    with pytest.raises(ShapeError, match=r"points\.ply: no triangles found"):
        load_shape(ShapeSpec.of("points.ply"), tmp_path)


def test_zero_volume_meshes(tmp_path: Path) -> None:
    # A closed tetrahedron squashed into a plane, and a box of zero height.
    square = [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]]
    flat = trimesh.Trimesh(square, [[0, 1, 2], [0, 3, 1], [1, 3, 2], [0, 2, 3]], process=False)
    flat.export(tmp_path / "flat.stl")
    trimesh.creation.box(extents=[1.0, 1.0, 0.0]).export(tmp_path / "sheet.stl")
    for name in ("flat.stl", "sheet.stl"):
        with pytest.raises(
            ShapeError, match=rf"{name[:-4]}\.stl: .*(no volume|flat or degenerate)"
        ):
            load_shape(ShapeSpec.of(name), tmp_path)


def test_file_shapes_take_only_the_repair_parameter(tmp_path: Path, ball) -> None:
    ball.export(tmp_path / "ball.stl")
    with pytest.raises(ConfigError, match="'axes'"):
        load_shape(ShapeSpec.of("ball.stl", {"axes": [1, 2, 3]}), tmp_path)
    with pytest.raises(ConfigError, match="'repair'"):
        load_shape(ShapeSpec.of("ball.stl", {"repair": "yes"}), tmp_path)
