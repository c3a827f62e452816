"""Figures: valid images, a picture that shows the aggregate, atomic writes, clear errors."""

from __future__ import annotations

from pathlib import Path

import matplotlib.image as mpimg
import numpy as np
import PIL.Image
import pytest
import trimesh
from matplotlib.figure import Figure
from scipy.spatial.transform import Rotation

from scarlet.config.units import length_unit_label
from scarlet.errors import ScarletError
from scarlet.placements import Aggregate, Placement, ShapeSpec
from scarlet.plotting import charts, history, raster, render
from scarlet.plotting import soup as soups
from scarlet.shapes.placed_meshes import placed_meshes
from scarlet.shapes.shape import load_shape

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def read_png(path: Path) -> np.ndarray:
    """The RGB pixels of a PNG file, after checking its signature."""
    assert path.read_bytes()[:8] == PNG_SIGNATURE
    return mpimg.imread(path)[..., :3]


def no_leftovers(folder: Path) -> list[str]:
    """Names of temporary files that atomic writes left behind."""
    return [p.name for p in folder.iterdir() if ".tmp" in p.name]


def sphere(radius: float, centre=(0.0, 0.0, 0.0), subdivisions: int = 3) -> trimesh.Trimesh:
    mesh = trimesh.creation.icosphere(subdivisions=subdivisions, radius=radius)
    return mesh.apply_translation(centre)


@pytest.fixture
def coated_sphere() -> list[trimesh.Trimesh]:
    """A core of radius 1 with six touching spheres of radius 0.4 on the axes."""
    directions = np.vstack([np.eye(3), -np.eye(3)])
    return [sphere(1.0, subdivisions=4)] + [sphere(0.4, 1.4 * d) for d in directions]


def history_rows(n: int) -> list[dict[str, float]]:
    k = np.arange(1, n + 1)
    porosity = 0.6 * (1.0 - np.exp(-k / 10.0))
    return [
        {
            "n_particles": int(i),
            "porosity": float(p),
            "size": 10.0 + 0.1 * i,
            "density": 2600.0 * (1.0 - p),
        }
        for i, p in zip(k, porosity, strict=True)
    ]


# ----------------------------------------------------------------------------------------
# The rasteriser
# ----------------------------------------------------------------------------------------


def render_buffers(meshes, elevation=20.0, azimuth=30.0, size=400, half_width=2.0):
    soup = soups.orient_outward(soups.gather(meshes), len(meshes))
    vertices, faces, face_body = soup.vertices, soup.faces, soup.face_body
    basis = raster.view_basis(elevation, azimuth)
    screen = vertices @ basis.T
    scale = size / (2.0 * half_width)
    u = (screen[:, 0] + half_width) * scale
    v = (half_width - screen[:, 1]) * scale
    front = raster.FrontFaces(u, v, screen[:, 2], faces, size)
    depth, seen = front.scan(0, size)
    face = np.where(seen >= 0, front.index[seen], -1)
    pixel = np.flatnonzero(face >= 0)
    weights = raster.barycentric(front.planes[:6], seen[pixel], pixel, size)
    return depth, face, weights, face_body, scale


def test_view_basis_is_a_rotation_with_z_up():
    basis = raster.view_basis(25.0, -60.0)
    assert np.allclose(basis @ basis.T, np.eye(3))
    assert np.isclose(np.linalg.det(basis), 1.0)
    assert basis[1, 2] > 0  # screen up has a positive z component
    assert np.allclose(raster.view_basis(90.0, 0.0)[2], [0.0, 0.0, 1.0])


def test_sphere_covers_its_projected_disc():
    mesh = sphere(1.0, subdivisions=5)
    depth, face, weights, _, scale = render_buffers([mesh])
    covered = int((face >= 0).sum())
    # The polyhedron is inscribed in the sphere: its outline lies within 0.2 % inside.
    assert covered == pytest.approx(np.pi * scale**2, rel=0.01)
    # Nearest depth is the sphere's front surface, in any direction of view.
    assert depth.max() == pytest.approx(1.0, abs=2e-3)
    # Barycentric weights of every covered pixel are a partition of unity.
    assert weights.shape == (covered, 3)
    assert np.allclose(weights.sum(axis=1), 1.0, atol=1e-5)
    assert (weights >= 0).all()


def test_inside_out_body_is_drawn_like_an_outward_one():
    outward = sphere(1.0)
    inverted = outward.copy()
    inverted.invert()
    front = render_buffers([outward])[1] >= 0
    back = render_buffers([inverted])[1] >= 0
    assert np.array_equal(front, back)


def test_nearer_body_hides_farther_one():
    # Looking down +x (elevation 0, azimuth 0) the body at larger x is nearer.
    near, far = sphere(0.5, (1.0, 0.0, 0.0)), sphere(0.8, (-1.0, 0.0, 0.0))
    depth, face, _, face_body, _ = render_buffers([far, near], elevation=0.0, azimuth=0.0)
    centre = 200 * 400 + 200
    assert face_body[face[centre]] == 1
    assert depth[centre] == pytest.approx(1.5, abs=5e-3)
    # The far body still shows around the near one, in the pixels it alone covers.
    bodies = set(face_body[face[face >= 0]].tolist())
    assert bodies == {0, 1}


def test_simplify_meets_the_face_budget_and_keeps_bodies_apart():
    meshes = [sphere(1.0, (3.0 * k, 0.0, 0.0), subdivisions=4) for k in range(4)]
    simple = soups.simplify(soups.gather(meshes), pixel=0.01, max_triangles=2000)
    new_vertices, new_faces, new_body = simple.vertices, simple.faces, simple.face_body
    assert 0 < len(new_faces) <= 2000
    assert set(new_body.tolist()) == {0, 1, 2, 3}
    # No face joins two bodies: each face's corners lie near its own sphere's surface.
    centres = np.array([[3.0 * b, 0.0, 0.0] for b in new_body])
    radii = np.linalg.norm(new_vertices[new_faces] - centres[:, None, :], axis=2)
    assert np.abs(radii - 1.0).max() < 0.3


def test_clustering_of_far_apart_bodies_falls_back_to_row_comparison():
    # 1e12 apart with cells of 1e-3: more cells than an int64 index can count.
    near = soups.gather([sphere(1.0), sphere(1.0, (3.0, 0.0, 0.0))])
    far = soups.gather([sphere(1.0), sphere(1.0, (1e12, 0.0, 0.0))])
    assert len(soups.cluster_vertices(far, 1e-3).faces) == len(
        soups.cluster_vertices(near, 1e-3).faces
    )
    # A cell larger than a body collapses it completely.
    assert len(soups.cluster_vertices(near, 10.0).faces) == 0


# ----------------------------------------------------------------------------------------
# plot_aggregate
# ----------------------------------------------------------------------------------------


def colour_masks(image: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Pixels in the core's orange hue and in the coating's neutral grey."""
    r, g, b = image[..., 0], image[..., 1], image[..., 2]
    orange = (r > g + 0.12) & (g > b + 0.05) & (r > 0.25)
    grey = (np.abs(r - g) < 0.04) & (np.abs(g - b) < 0.06) & (g > 0.15) & (g < 0.9)
    return orange, grey


def test_plot_aggregate_shows_core_and_coating(tmp_path, coated_sphere):
    out = tmp_path / "aggregate.png"
    render.plot_aggregate(coated_sphere, out, title="test", unit="µm", resolution=300)
    image = read_png(out)
    assert image.shape[0] > 300 and image.shape[1] > 2 * 300  # two panels side by side
    assert image.std() > 0.1
    orange, grey = colour_masks(image)
    assert orange.mean() > 0.02
    assert grey.mean() > 0.01
    # Shaded, not flat: the core's orange spans a range of brightness.
    assert np.ptp(image[orange][:, 0]) > 0.3
    assert no_leftovers(tmp_path) == []


def test_plot_aggregate_colours_follow_core_count(tmp_path, coated_sphere):
    out = tmp_path / "all_coating.png"
    render.plot_aggregate(coated_sphere, out, core_count=0, resolution=200)
    orange, grey = colour_masks(read_png(out))
    assert orange.sum() < 50  # no core colour anywhere, legend included
    assert grey.mean() > 0.05


def test_plot_aggregate_is_deterministic(tmp_path, coated_sphere):
    first, second = tmp_path / "a.png", tmp_path / "b.png"
    render.plot_aggregate(coated_sphere, first, resolution=200)
    render.plot_aggregate(coated_sphere, second, resolution=200)
    assert np.array_equal(read_png(first), read_png(second))


def test_plot_aggregate_simplifies_big_aggregates(tmp_path):
    rng = np.random.default_rng(4)
    meshes = [sphere(3.0, subdivisions=4)]
    for direction in rng.normal(size=(60, 3)):
        meshes.append(sphere(0.6, 3.4 * direction / np.linalg.norm(direction)))
    out = tmp_path / "big.png"
    render.plot_aggregate(meshes, out, max_triangles=5_000, resolution=300, views=[(30, 45)])
    orange, grey = colour_masks(read_png(out))
    assert orange.mean() > 0.01 and grey.mean() > 0.01


def test_plot_aggregate_real_shapes(tmp_path, menger2_stl, particle_stl):
    core = trimesh.load(menger2_stl, force="mesh")
    coating = trimesh.load(particle_stl, force="mesh")
    core.merge_vertices()
    coating.merge_vertices()
    coating.apply_translation(-coating.center_mass)
    coating.apply_scale(0.3 / np.linalg.norm(coating.vertices, axis=1).max())
    meshes = [core] + [coating.copy().apply_translation([x, 0.0, 1.1]) for x in (-0.4, 0.4)]
    out = tmp_path / "menger.png"
    render.plot_aggregate(meshes, out, unit="mm", resolution=250)
    orange, grey = colour_masks(read_png(out))
    assert orange.mean() > 0.02 and grey.mean() > 0.002


def test_plot_aggregate_rejects_bad_input(tmp_path, coated_sphere):
    with pytest.raises(ValueError, match="at least one mesh"):
        render.plot_aggregate([], tmp_path / "x.png")
    with pytest.raises(ValueError, match="core_count"):
        render.plot_aggregate(coated_sphere, tmp_path / "x.png", core_count=99)
    broken = coated_sphere[1].copy()
    broken.vertices[0] = [np.nan, 0.0, 0.0]
    with pytest.raises(ValueError, match=r"meshes \[1\]"):
        render.plot_aggregate([coated_sphere[0], broken], tmp_path / "x.png")
    with pytest.raises(ScarletError, match="cannot write a figure as 'xyz'"):
        render.plot_aggregate(coated_sphere, tmp_path / "x.xyz", resolution=64)
    assert list(tmp_path.iterdir()) == []


def ellipsoid_aggregate(n: int = 12) -> tuple[Aggregate, dict]:
    """A sphere core with rotated, variously sized ellipsoids around it."""
    core_spec = ShapeSpec.of("sphere", {"subdivisions": 4})
    coat_spec = ShapeSpec.of("ellipsoid", {"axes": [3.0, 2.0, 1.0], "subdivisions": 3})
    shapes = {spec: load_shape(spec) for spec in (core_spec, coat_spec)}
    rng = np.random.default_rng(7)
    particles = []
    for k in range(n):
        direction = rng.normal(size=3)
        direction /= np.linalg.norm(direction)
        rotation = Rotation.random(random_state=rng).as_matrix()
        scale = 0.1 * 2.0 ** (k % 3)
        particles.append(Placement(coat_spec, scale, rotation, 0.75 * direction))
    aggregate = Aggregate(Placement(core_spec, 1.0, np.eye(3), np.zeros(3)), particles)
    return aggregate, shapes


def test_plot_placements_matches_the_placed_meshes(tmp_path):
    aggregate, shapes = ellipsoid_aggregate()
    record, meshes = tmp_path / "record.png", tmp_path / "meshes.png"
    render.plot_placements(aggregate, shapes, record, resolution=300)
    render.plot_aggregate(placed_meshes(aggregate, shapes), meshes, resolution=300)
    a, b = read_png(record), read_png(meshes)
    assert a.shape == b.shape
    # Same bodies at the same places: only the sub-pixel simplification differs.
    assert np.abs(a - b).mean() < 0.005
    orange_a, grey_a = colour_masks(a)
    orange_b, grey_b = colour_masks(b)
    assert (orange_a != orange_b).mean() < 0.002 and (grey_a != grey_b).mean() < 0.005


def test_plot_placements_within_a_small_budget(tmp_path):
    aggregate, shapes = ellipsoid_aggregate(40)
    soup = soups.placement_soup(aggregate, shapes, pixel=0.005, max_triangles=3_000)
    assert 0 < len(soup.faces) <= 3_000
    assert set(soup.face_body.tolist()) == set(range(len(aggregate)))
    out = tmp_path / "small_budget.png"
    render.plot_placements(aggregate, shapes, out, max_triangles=3_000, resolution=200)
    orange, grey = colour_masks(read_png(out))
    assert orange.mean() > 0.01 and grey.mean() > 0.01


def test_plot_placements_needs_every_shape(tmp_path):
    aggregate, shapes = ellipsoid_aggregate(3)
    core_only = {aggregate.core.shape: shapes[aggregate.core.shape]}
    with pytest.raises(ValueError, match=r"no loaded shape for ellipsoid\(axes"):
        render.plot_placements(aggregate, core_only, tmp_path / "x.png")
    assert list(tmp_path.iterdir()) == []


# ----------------------------------------------------------------------------------------
# Atomic output
# ----------------------------------------------------------------------------------------


def test_failure_while_saving_leaves_no_file(tmp_path, monkeypatch, coated_sphere):
    def half_written(self, fname, **kwargs):
        Path(fname).write_bytes(PNG_SIGNATURE + b"truncated")
        raise OSError("disk full")

    monkeypatch.setattr(PIL.Image.Image, "save", half_written)
    with pytest.raises(OSError, match="disk full"):
        render.plot_aggregate(coated_sphere, tmp_path / "aggregate.png", resolution=64)
    with pytest.raises(OSError, match="disk full"):
        history.plot_history(history_rows(5), tmp_path / "porosity.png")
    monkeypatch.setattr(Figure, "savefig", half_written)
    with pytest.raises(OSError, match="disk full"):
        charts.plot_xy(
            {"a": ([1.0, 2.0], [1.0, 2.0], None)}, tmp_path / "xy.png", xlabel="x", ylabel="y"
        )
    assert list(tmp_path.iterdir()) == []


def test_failure_keeps_the_previous_file(tmp_path, monkeypatch):
    out = tmp_path / "porosity.png"
    history.plot_history(history_rows(5), out)
    before = out.read_bytes()

    def failing(self, fname, **kwargs):
        Path(fname).write_bytes(b"partial")
        raise RuntimeError("interrupted")

    monkeypatch.setattr(PIL.Image.Image, "save", failing)
    with pytest.raises(RuntimeError):
        history.plot_history(history_rows(50), out)
    assert out.read_bytes() == before
    assert no_leftovers(tmp_path) == []


# ----------------------------------------------------------------------------------------
# plot_history
# ----------------------------------------------------------------------------------------


def test_plot_history_from_rows_and_from_columns(tmp_path):
    rows = history_rows(30)
    history.plot_history(rows, tmp_path / "rows.png", title="run", unit="µm")
    columns = {key: [row[key] for row in rows] for key in rows[0]}
    history.plot_history(columns, tmp_path / "columns.png")
    a, b = read_png(tmp_path / "rows.png"), read_png(tmp_path / "columns.png")
    assert a.shape[0] > a.shape[1]  # porosity and D_agg panels stacked
    assert a.std() > 0.05 and b.std() > 0.05


def test_plot_history_porosity_only(tmp_path):
    rows = [
        {"n_particles": r["n_particles"], "porosity": r["porosity"], "backend": "spheres"}
        for r in history_rows(8)
    ]
    history.plot_history(rows, tmp_path / "p.png")
    image = read_png(tmp_path / "p.png")
    assert image.shape[1] > image.shape[0]  # one panel only


def test_empty_history_gives_a_plot_with_a_note(tmp_path):
    out = tmp_path / "empty.png"
    history.plot_history([], out)
    assert read_png(out).std() > 0.01


def test_bad_history_is_a_clear_error(tmp_path):
    with pytest.raises(ScarletError, match="lacks column 'porosity'"):
        history.plot_history(
            [{"n_particles": 1, "porosity": 0.1}, {"n_particles": 2}], tmp_path / "x.png"
        )
    with pytest.raises(ScarletError, match="lacks the 'porosity' column"):
        history.plot_history([{"n_particles": 1, "density": 2.0}], tmp_path / "x.png")
    with pytest.raises(ScarletError, match="lacks the 'porosity' column"):
        history.plot_history({"n_particles": [1, 2]}, tmp_path / "x.png")
    with pytest.raises(ScarletError, match="differ in length"):
        history.plot_history({"n_particles": [1, 2], "porosity": [0.1]}, tmp_path / "x.png")
    with pytest.raises(ScarletError, match="non-numeric"):
        history.plot_history([{"n_particles": 1, "porosity": "high"}], tmp_path / "x.png")
    assert list(tmp_path.iterdir()) == []


# ----------------------------------------------------------------------------------------
# plot_bands and plot_xy
# ----------------------------------------------------------------------------------------


def test_band_statistics_of_ragged_curves():
    stats = charts.band_statistics([[0.0, 0.0, 0.0], [1.0, 1.0], [0.5, np.nan]])
    assert stats["x"].tolist() == [1, 2, 3]
    assert stats["count"].tolist() == [3, 2, 1]
    assert np.allclose(stats["mean"], [0.5, 0.5, 0.0])
    # Percentiles with linear interpolation over the repetitions present at each x.
    assert np.allclose(stats["low"][:2], [0.16, 0.16])
    assert np.allclose(stats["high"][:2], [0.84, 0.84])
    assert np.isnan(stats["low"][2]) and np.isnan(stats["high"][2])
    with pytest.raises(ValueError, match="no values"):
        charts.band_statistics([[], [np.nan]])


def test_plot_bands(tmp_path):
    rng = np.random.default_rng(0)
    curves = {
        "spheres": [0.6 + 0.02 * rng.normal(size=n) for n in (40, 35, 50)],
        "exact": [0.5 + 0.02 * rng.normal(size=40) for _ in range(4)],
        "single": [[0.3, 0.35, 0.4]],
    }
    out = tmp_path / "bands.png"
    charts.plot_bands(curves, out, title="ensemble")
    assert read_png(out).std() > 0.05
    with pytest.raises(ValueError, match="at least one label"):
        charts.plot_bands({}, out)
    with pytest.raises(ValueError, match="'empty' has no data"):
        charts.plot_bands({"ok": [[0.1]], "empty": [[]]}, out)


def test_plot_xy(tmp_path):
    out = tmp_path / "sweep.png"
    points = {
        "spheres": ([10, 100, 1000], [0.55, 0.5, 0.48], [0.02, 0.01, 0.01]),
        "exact": ([10, 100, 1000], [0.47, 0.47, 0.47], None),
    }
    charts.plot_xy(points, out, "spheres per particle", "final porosity", "sweep", xscale="log")
    assert read_png(out).std() > 0.05
    with pytest.raises(ValueError, match="different lengths"):
        charts.plot_xy({"bad": ([1, 2], [0.1], None)}, out, "x", "y")
    with pytest.raises(ValueError, match="at least one series"):
        charts.plot_xy({}, out, "x", "y")


def test_scale_bar_lengths_are_round():
    assert render._nice_length(0.37) == 0.2
    assert render._nice_length(5.0) == 5.0
    assert render._nice_length(99.0) == 50.0
    assert render._nice_length(123.0) == 100.0


def test_length_unit_label():
    assert length_unit_label(1e-6) == "µm"
    assert length_unit_label(1e-3) == "mm"
    assert length_unit_label(1.0) == "m"
    assert length_unit_label(2.5e-5) == "2.5e-05 m"


def test_downsample_averages_blocks_as_the_reshaped_mean():
    image = np.random.default_rng(0).random((12, 18, 3), dtype=np.float32)
    reference = image.reshape(6, 2, 9, 2, 3).mean(axis=(1, 3))
    fast = raster.downsample(image, 2)
    assert fast.shape == (6, 9, 3) and fast.dtype == np.float32
    assert np.allclose(fast, reference, rtol=0.0, atol=1e-6)
    assert raster.downsample(image, 3).shape == (4, 6, 3)
