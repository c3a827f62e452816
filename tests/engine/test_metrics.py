"""Envelope hull and metrics against analytic values."""

import math

import numpy as np
import pytest
import trimesh
from scipy.spatial import ConvexHull

from scarlet.config.build_config import BuildConfig
from scarlet.growth.driver import grow
from scarlet.metrics.envelope import EnvelopePoints, HullTracker
from scarlet.metrics.fractal import fractal_fit
from scarlet.metrics.growth_metrics import coordination, evaluate
from scarlet.placements import Aggregate, Placement, ShapeSpec
from scarlet.shapes.shape import centred_shape


def test_hull_tracker_matches_a_full_hull_and_keeps_only_hull_vertices():
    rng = np.random.default_rng(0)
    tracker = HullTracker()
    seen = []
    for _ in range(20):
        pts = rng.normal(size=(50, 3))
        seen.append(pts)
        tracker.add(pts)
    full = trimesh.convex.convex_hull(np.vstack(seen))
    assert math.isclose(tracker.volume, full.volume, rel_tol=1e-9)
    assert len(tracker.points) < 1000


def test_hull_tracker_after_every_body_equals_the_hull_of_everything_seen():
    # Bodies of 60 points on small spheres, some inside the hull, some poking out, some
    # outside it: after each one the volume is the full hull's, and a body inside the
    # hull reports no point outside it.
    rng = np.random.default_rng(3)
    tracker = HullTracker()
    rebuilds = []
    rebuild = tracker._rebuild
    tracker._rebuild = lambda points: rebuilds.append(1) or rebuild(points)
    seen = []
    inside_bodies = 0
    for k in range(60):
        centre = rng.normal(size=3) * (0.3 if k % 3 == 0 else 1.5)
        direction = rng.normal(size=(60, 3))
        body = centre + 0.4 * direction / np.linalg.norm(direction, axis=1, keepdims=True)
        if k > 4 and not len(tracker.outside(body)):
            inside_bodies += 1
        seen.append(body)
        volume = tracker.add(body)
        full = trimesh.convex.convex_hull(np.vstack(seen))
        assert math.isclose(volume, full.volume, rel_tol=1e-9)
    assert inside_bodies > 5  # the shortcut was taken, and stayed exact
    assert len(rebuilds) < 10  # most bodies only replaced the facets they see
    hull = ConvexHull(np.vstack(seen))
    assert sorted(map(tuple, tracker.points)) == sorted(map(tuple, hull.points[hull.vertices]))


def test_hull_tracker_degenerate_points_have_no_volume():
    tracker = HullTracker()
    assert tracker.add(np.zeros((3, 3))) == 0.0
    # The origin and the three unit points span a tetrahedron of volume 1/6.
    assert math.isclose(tracker.add(np.eye(3)), 1 / 6)
    tracker2 = HullTracker()
    assert tracker2.add([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]]) == 0.0


def _cube_shape():
    return centred_shape(ShapeSpec.of("unit-cube"), trimesh.creation.box((1, 1, 1)), "cube")


def test_two_cubes_side_by_side_have_zero_mesh_porosity():
    cube = _cube_shape()
    shapes = {cube.spec: cube}
    core = Placement(cube.spec, 1.0, np.eye(3), np.zeros(3))
    side = Placement(cube.spec, 1.0, np.eye(3), [1.0, 0, 0], contacts=(0,))
    metrics, history = evaluate(Aggregate(core, [side]), shapes, EnvelopePoints("mesh"), 2000.0)
    assert abs(metrics["porosity"]) < 1e-12
    assert math.isclose(metrics["volume_solid"], 2.0)
    assert math.isclose(metrics["size"], (12 / math.pi) ** (1 / 3))
    assert math.isclose(metrics["density"], 2000.0)
    assert math.isclose(metrics["mass"], 2000.0 * 2.0 * 1e-18)
    # Radius of gyration of a 2×1×1 box: sqrt((4 + 1 + 1) / 12).
    assert math.isclose(metrics["radius_gyration"], math.sqrt(0.5), rel_tol=1e-9)
    assert history[0]["n_particles"] == 1
    assert metrics["coordination_number"] == 1.0


def test_diagonal_cubes_porosity_is_analytic():
    cube = _cube_shape()
    shapes = {cube.spec: cube}
    core = Placement(cube.spec, 1.0, np.eye(3), np.zeros(3))
    diag = Placement(cube.spec, 1.0, np.eye(3), [1.0, 1.0, 0.0], contacts=(0,))
    metrics, _ = evaluate(Aggregate(core, [diag]), shapes, EnvelopePoints("mesh"))
    # Hull of two unit squares touching at a corner, extruded by 1: area 3 (2 + 2 triangles of 1/2).
    assert math.isclose(metrics["volume_envelope"], 3.0, rel_tol=1e-9)
    assert math.isclose(metrics["porosity"], 1 / 3, rel_tol=1e-9)


def test_coordination_of_a_chain_is_hit_and_stick():
    cube = _cube_shape()
    placements = [
        Placement(cube.spec, 1.0, np.eye(3), [i, 0, 0], contacts=(i - 1,)) for i in range(1, 6)
    ]
    agg = Aggregate(Placement(cube.spec, 1.0, np.eye(3), np.zeros(3)), placements)
    n = len(agg)
    c = coordination(agg)
    assert c["n_contacts"] == n - 1
    assert math.isclose(c["coordination_number"], 2 * (n - 1) / n)
    assert c["coordination_max"] == 2


def synthetic_growth(dimension: float, decades: float, rows: int = 200):
    """V and R_g of an aggregate whose coating follows V / v = 1.3 (R_g / a)^D exactly,
    from a core of volume 1 over ``decades`` of R_g.
    """
    a, v = 0.5, 0.6
    rg = a * np.logspace(0.0, decades, rows) * 2.0
    return 1.3 * v * (rg / a) ** dimension, rg, v, a


@pytest.mark.parametrize("dimension", [2.0, 3.0])
def test_fractal_fit_recovers_a_known_mass_radius_exponent(dimension):
    volumes, rg, v, a = synthetic_growth(dimension, decades=2.0)
    core = volumes[0] / 4  # the coating outweighs the core from the first row on
    fit = fractal_fit(volumes, rg, core, v, a)
    assert fit["fractal_dimension"] == pytest.approx(dimension, rel=1e-9)
    low, high = fit["fractal_dimension_ci95"]
    assert low - 1e-9 <= dimension <= high + 1e-9 and high - low < 1e-6
    assert fit["fractal_prefactor"] == pytest.approx(1.3, rel=1e-9)
    assert fit["fractal_dimension_note"] is None


def test_fractal_fit_ignores_the_core_dominated_start():
    volumes, rg, v, a = synthetic_growth(2.0, decades=2.0)
    core = volumes[50] / 2  # rows before 50: the core outweighs the coating
    noisy = volumes.copy()
    noisy[:50] = core * 1.01  # what a core-dominated start looks like: V barely grows
    fit = fractal_fit(noisy, rg, core, v, a)
    assert fit["fractal_fit_rows"] == 150
    assert fit["fractal_dimension"] == pytest.approx(2.0, rel=1e-9)


def test_fractal_dimension_is_missing_with_a_reason_below_a_decade():
    volumes, rg, v, a = synthetic_growth(2.5, decades=0.9)
    fit = fractal_fit(volumes, rg, volumes[0] / 4, v, a)
    assert fit["fractal_dimension"] is None and fit["fractal_dimension_ci95"] is None
    assert "decade" in fit["fractal_dimension_note"]
    assert fit["fractal_fit_span"] == pytest.approx(10**0.9)


def test_fractal_dimension_above_three_is_never_reported():
    volumes, rg, v, a = synthetic_growth(4.5, decades=1.5)
    rng = np.random.default_rng(1)
    fit = fractal_fit(volumes * np.exp(rng.normal(0, 0.01, volumes.size)), rg, 1e-9, v, a)
    assert fit["fractal_dimension"] is None
    assert "not within [1, 3]" in fit["fractal_dimension_note"]


def test_fractal_dimension_of_a_cored_build_says_why_it_is_missing():
    # A 10-unit core coated by 40 small ellipsoids: the coating never outweighs the core.
    doc = {
        "core": {"shape": "sphere", "size": 10.0},
        "coating": [{"shape": "ellipsoid", "axes": [3.0, 2.0, 1.0]}],
        "sizes": {"values": [2.0, 3.0] * 20},
        "spheres": {"n_spheres": 20},
    }
    metrics = grow(BuildConfig.from_dict(doc, ".")).metrics
    assert metrics["fractal_dimension"] is None
    assert "outweighs the core" in metrics["fractal_dimension_note"]


@pytest.mark.slow
def test_ballistic_aggregate_of_equal_spheres_has_a_fractal_dimension_near_three():
    # Ballistic particle–cluster aggregation (loose setup, core of the particles' size):
    # 2,000 equal spheres span 12-fold in R_g; the literature gives D_f ≈ 2.9–3.
    doc = {
        "core": {"shape": "sphere", "size": 1.0, "subdivisions": 2},
        "coating": [{"shape": "sphere", "subdivisions": 2}],
        "sizes": {"values": [1.0] * 2000},
        "spheres": {"n_spheres": 1},
        "placement": {"seed": 2},
    }
    metrics = grow(BuildConfig.from_dict(doc, ".")).metrics
    assert metrics["fractal_fit_span"] >= 10.0
    assert 2.7 <= metrics["fractal_dimension"] <= 3.0, metrics["fractal_dimension_note"]
    low, high = metrics["fractal_dimension_ci95"]
    assert 1.0 <= low <= metrics["fractal_dimension"] <= high <= 3.0
