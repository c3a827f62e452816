"""The streamed binary STL of placed meshes: size budget, triangle count, read-back."""

import numpy as np
import pytest
import trimesh
from scipy.spatial.transform import Rotation

import scarlet.shapes.placed_meshes
from scarlet.errors import ConfigError
from scarlet.placements import Aggregate, Placement, ShapeSpec
from scarlet.shapes.placed_meshes import STL_HEADER_BYTES, STL_TRIANGLE_BYTES, write_placed_meshes
from scarlet.shapes.shape import load_shape


@pytest.fixture(scope="module")
def grid():
    """27 fine-ash ellipsoids (5,120 triangles each) on a 3×3×3 grid, apart."""
    shape = load_shape(ShapeSpec("fine_ash"), ".")
    rng = np.random.default_rng(5)
    placements = []
    for k, centre in enumerate(np.stack(np.meshgrid(*[np.arange(3)] * 3), -1).reshape(-1, 3)):
        rotation = Rotation.random(random_state=rng).as_matrix()
        placements.append(Placement(shape.spec, 1.0 + 0.1 * k, rotation, 80.0 * centre))
    return Aggregate(placements[0], placements[1:]), {shape.spec: shape}


def _expected_bounds(aggregate, shapes):
    points = np.vstack([p.apply(shapes[p.shape].mesh.vertices) for p in aggregate.placements])
    return points.min(axis=0), points.max(axis=0)


def test_budgeted_stl_fits_and_reads_back_as_every_particle(grid, tmp_path, monkeypatch):
    aggregate, shapes = grid
    calls = []
    real = scarlet.shapes.placed_meshes.decimated
    monkeypatch.setattr(
        scarlet.shapes.placed_meshes, "decimated", lambda *a: calls.append(1) or real(*a)
    )
    budget = 27 * 400 * STL_TRIANGLE_BYTES + STL_HEADER_BYTES
    facts = write_placed_meshes(aggregate, shapes, tmp_path / "a.stl", max_bytes=budget)
    path = tmp_path / "a.stl"
    assert len(calls) == 1  # one shape, decimated once, not once per particle
    assert path.stat().st_size == facts["stl_bytes"] <= budget
    assert 300 <= facts["stl_triangles_per_particle"] <= 400
    assert facts["stl_triangles"] == 27 * facts["stl_triangles_per_particle"]
    mesh = trimesh.load(path)
    assert len(mesh.faces) == facts["stl_triangles"]
    bodies = mesh.split(only_watertight=False)
    assert len(bodies) == 27 and all(b.is_watertight for b in bodies)
    low, high = _expected_bounds(aggregate, shapes)
    np.testing.assert_allclose(mesh.bounds, [low, high], atol=0.03 * 28.9 * 3.6)
    assert list(tmp_path.iterdir()) == [path]  # no temporary file left


def test_full_resolution_stl_holds_every_triangle(grid, tmp_path):
    aggregate, shapes = grid
    facts = write_placed_meshes(aggregate, shapes, tmp_path / "a.stl")
    assert facts["stl_triangles"] == 27 * 5120
    mesh = trimesh.load(tmp_path / "a.stl")
    assert len(mesh.faces) == 27 * 5120
    np.testing.assert_allclose(mesh.bounds, _expected_bounds(aggregate, shapes), rtol=1e-6)
    # Unit normals pointing outward: every body's signed volume is positive.
    assert all(b.volume > 0 for b in mesh.split(only_watertight=False))


def test_a_budget_below_the_coarsest_resolution_is_refused(grid, tmp_path):
    aggregate, shapes = grid
    with pytest.raises(ConfigError, match=r"27 particles.*stl = false"):
        write_placed_meshes(aggregate, shapes, tmp_path / "a.stl", max_bytes=10_000)
    assert not (tmp_path / "a.stl").exists()
