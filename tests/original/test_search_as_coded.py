"""The contact search as SCARLET-1.0 coded it (scarlet_spheres.contact, stepping_start =
"ray_exit", outward_steps = "growing") and the preset that selects it.
"""

from __future__ import annotations

import numpy as np
import pytest

from scarlet.config.build_config import BuildConfig
from scarlet.errors import ConfigError
from scarlet.growth.driver import Grower
from scarlet.placements import ShapeSpec
from scarlet.shapes.shape import load_shape
from scarlet_spheres.backend import SphereBackend
from scarlet_spheres.clusters import MovingSpheres
from scarlet_spheres.contact import analytic_contact, ray_exit_travel, stepping_contact
from scarlet_spheres.sphere_set import SphereSet

X = np.array([1.0, 0.0, 0.0])


def _set_of(*spheres: tuple[list[float], float]) -> SphereSet:
    scene = SphereSet()
    for centre, radius in spheres:
        scene.add(np.array([centre]), np.array([radius]), np.array([0, 1]))
    return scene


def _single(centre: list[float], radius: float) -> MovingSpheres:
    return MovingSpheres(np.array([centre]), np.array([radius]), np.array([0, 1]), -X)


def _as_coded(scene: SphereSet, moving: MovingSpheres, size: float = 2.0):
    """The search as SCARLET-1.0 coded it, δ = 0.01, δ₂ = 0.0005, line through the body."""
    return stepping_contact(
        scene,
        moving,
        100.0,
        1e-9,
        size,
        0.01,
        0.0005,
        start="ray_exit",
        outward="growing",
        line_point=moving.centres[0],
    )


def test_ray_exit_travel_is_the_first_sphere_entry_of_the_line() -> None:
    scene = _set_of(([0.0, 0.0, 0.0], 1.0), ([-3.0, 0.0, 0.0], 1.5))
    assert ray_exit_travel(scene, np.array([5.0, 0.0, 0.0]), -X) == pytest.approx(4.0)
    # Off the axis by 0.6: the chord of the unit sphere is 2·0.8 long.
    assert ray_exit_travel(scene, np.array([5.0, 0.6, 0.0]), -X) == pytest.approx(4.2)
    # The whole line counts (the original intersects the line, not the half-ray).
    assert ray_exit_travel(scene, np.array([-10.0, 0.0, 0.0]), -X) == pytest.approx(-11.0)
    assert ray_exit_travel(scene, np.array([5.0, 2.0, 0.0]), -X) == np.inf


def test_as_coded_steps_in_from_one_size_beyond_the_exit_and_out_with_growing_steps() -> None:
    scene = _set_of(([0.0, 0.0, 0.0], 1.0))
    moving = _single([10.0, 0.0, 0.0], 1.0)
    size, step, fine = 2.0, 0.05, 0.0005
    result = stepping_contact(
        scene,
        moving,
        100.0,
        1e-9,
        size,
        step,
        fine,
        start="ray_exit",
        outward="growing",
        line_point=moving.centres[0],
    )
    # Start one size beyond the exit point x = 1, i.e. at x = 3 (travel 7); inward steps
    # 0.1, 0.2, 0.3, 0.4 reach travel 8.0 (touching, not overlapping), 0.5 overlaps at 8.5.
    travel = 7.0 + 0.1 * np.arange(1, 6).cumsum()
    assert travel[-1] == pytest.approx(8.5)
    # Back out by 0.001, 0.002, ...: the first free travel after 8.5.
    back = 8.5 - 0.001 * np.arange(1, 40).cumsum()
    expected = back[back <= 8.0][0]
    assert result.contact.travel == pytest.approx(expected)
    assert result.contact.partners == (0,)
    # The last step was m·δ₂·size, and the gap left is below it.
    assert result.resolution == pytest.approx(0.001 * (np.flatnonzero(back <= 8.0)[0] + 1))
    assert 0.0 <= 8.0 - result.contact.travel <= result.resolution
    # 6 inward tests and far fewer outward ones than constant steps would take (500).
    assert result.n_tests < 40


def test_as_coded_start_can_land_where_no_arriving_particle_could() -> None:
    # The line y = 0 meets only the sphere at the origin; the sphere beside the line at
    # x = 6 blocks a particle arriving from far away (first contact at x = 7.50), but the
    # as-coded search starts at x = 3, already past it, and stops on the origin's sphere.
    scene = _set_of(([0.0, 0.0, 0.0], 1.0), ([6.0, 1.2, 0.0], 1.0))
    moving = _single([20.0, 0.0, 0.0], 1.0)
    exact = analytic_contact(scene, moving, 100.0, 1e-9)
    assert 20.0 - exact.travel == pytest.approx(6.0 + np.sqrt(4.0 - 1.44))
    assert exact.partners == (1,)
    ours = stepping_contact(scene, moving, 100.0, 1e-9, 2.0, 0.01, 0.0005)
    assert ours.contact.partners == (1,)
    coded = _as_coded(scene, moving)
    assert coded.contact.partners == (0,)
    assert 20.0 - coded.contact.travel == pytest.approx(2.0, abs=coded.resolution)


def test_as_coded_start_falls_back_when_the_line_misses_everything() -> None:
    scene = _set_of(([0.0, 1.5, 0.0], 1.0))
    moving = _single([10.0, 0.0, 0.0], 1.0)
    coded = _as_coded(scene, moving)
    exact = analytic_contact(scene, moving, 100.0, 1e-9)
    assert 0.0 <= exact.travel - coded.contact.travel <= coded.resolution + 1e-12
    with pytest.raises(ValueError, match="line_point"):
        stepping_contact(scene, moving, 100.0, 1e-9, 2.0, 0.01, 0.0005, start="ray_exit")


def test_preset_selects_the_search_as_coded_and_our_default_keeps_first_contact() -> None:
    doc = {
        "preset": "scarlet-1.0",
        "core": {"shape": "sphere", "size": 10.0},
        "coating": [{"shape": "sphere"}],
        "sizes": {"values": [2.0]},
    }
    options = BuildConfig.from_dict(doc).backend_options["spheres"]
    assert (options["contact"], options["stepping_start"], options["outward_steps"]) == (
        "stepping",
        "ray_exit",
        "growing",
    )
    assert (options["step"], options["fine_step"]) == (0.01, 0.0005)
    doc.pop("preset")
    defaults = BuildConfig.from_dict(doc).backend_options["spheres"]
    assert (defaults["contact"], defaults["stepping_start"], defaults["outward_steps"]) == (
        "analytic",
        "bounding_sphere",
        "constant",
    )


def test_unknown_start_rule_is_a_config_error_naming_the_field() -> None:
    with pytest.raises(ConfigError, match="stepping_start"):
        SphereBackend.validate_options({"stepping_start": "from_far"})


def test_size_as_gives_a_fine_ash_shape_the_coarse_ash_length() -> None:
    # SCARLET-1.0's shape test, emulated: a 70 µm particle (equivalent diameter) gets the
    # coarse-ash maximum length 70·L/d_eq(coarse) but the fine-ash shape.
    doc = {
        "core": {"shape": "coarse_ash", "size": 270.0},
        "coating": [{"shape": "fine_ash", "size_as": "coarse_ash"}],
        "sizes": {"values": [70.0], "kind": "equivalent_diameter"},
    }
    grower = Grower(BuildConfig.from_dict(doc), cache_root=False)
    arrival = grower.arrivals[0]
    fine = grower.shapes[arrival.shape]
    coarse = load_shape(ShapeSpec("coarse_ash"))
    length = grower.arrival_scale(arrival) * fine.feret
    assert length == pytest.approx(70.0 * coarse.feret / coarse.equivalent_diameter)
    # The study's factor (1.14·1.35)^(1/3) = 1.155, to the built-in's rounding of its axes.
    assert length / 70.0 == pytest.approx((1.14 * 1.35) ** (1 / 3), rel=3e-3)
    # Without size_as the same size is the fine ash's own: a longer, thinner particle.
    doc["coating"][0].pop("size_as")
    plain = Grower(BuildConfig.from_dict(doc), cache_root=False)
    assert plain.arrival_scale(plain.arrivals[0]) * fine.feret > 1.2 * length
    doc["coating"][0]["size_as"] = "coarse-ash"
    with pytest.raises(ConfigError, match=r"size_as.*built-in"):
        BuildConfig.from_dict(doc)
