"""The contact search as SCARLET-1.0 coded it (scarlet_spheres.contact, stepping_start =
"ray_exit", outward_steps = "growing") and the preset that selects it."""

from __future__ import annotations

import numpy as np
import pytest

from scarlet.config.build_config import BuildConfig
from scarlet.errors import ConfigError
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
    coded = stepping_contact(
        scene,
        moving,
        100.0,
        1e-9,
        2.0,
        0.01,
        0.0005,
        start="ray_exit",
        outward="growing",
        line_point=moving.centres[0],
    )
    assert coded.contact.partners == (0,)
    assert 20.0 - coded.contact.travel == pytest.approx(2.0, abs=coded.resolution)


def test_as_coded_start_falls_back_when_the_line_misses_everything() -> None:
    scene = _set_of(([0.0, 1.5, 0.0], 1.0))
    moving = _single([10.0, 0.0, 0.0], 1.0)
    coded = stepping_contact(
        scene,
        moving,
        100.0,
        1e-9,
        2.0,
        0.01,
        0.0005,
        start="ray_exit",
        outward="growing",
        line_point=moving.centres[0],
    )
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
