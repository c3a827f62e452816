"""Drag laws and the terminal velocity: Stokes limit, standard drag curve, force balance."""

import math

import pytest
from fluids.drag import Clift, v_terminal

from scarlet.errors import ConfigError, ScarletError
from scarlet.settling.drag import LAWS, BagheriBonadonna, Ganser, drag_law
from scarlet.settling.ellipsoid import ellipsoid_descriptors
from scarlet.settling.fluid import air, named_fluid
from scarlet.settling.terminal import regime, stokes_velocity, terminal_velocity

G = 9.80665


def _sphere(diameter):
    return ellipsoid_descriptors(diameter / 2, diameter / 2, diameter / 2)


@pytest.mark.parametrize("law", list(LAWS))
def test_small_spheres_fall_at_the_stokes_velocity(law):
    water = named_fluid("water")
    sphere = _sphere(2e-6)
    result = terminal_velocity(sphere, 2500.0, water, G, law)
    exact = stokes_velocity(2e-6, 2500.0 - water.density, water, G)
    assert result.regime == "Stokes"
    assert result.velocity == pytest.approx(exact, rel=1e-4)


def test_an_ellipsoid_in_the_stokes_limit_falls_at_stokes_over_ks_and_times_k1():
    # A sub-millimetre ellipsoid in a very viscous oil: Re ~ 1e-7, creeping flow.
    body = ellipsoid_descriptors(3e-4, 2e-4, 1e-4)
    fluid = named_fluid("silicone-oil-10000cSt")
    stokes = stokes_velocity(body.equivalent_diameter, 2500.0 - fluid.density, fluid, G)
    k_s, _ = BagheriBonadonna.corrections(body, 2500.0 / fluid.density)
    k1, _ = Ganser.factors(body)
    assert k_s > 1.0 and k1 < 1.0  # a non-sphere falls slower
    bb = terminal_velocity(body, 2500.0, fluid, G, "bagheri-bonadonna")
    ganser = terminal_velocity(body, 2500.0, fluid, G, "ganser")
    assert bb.velocity == pytest.approx(stokes / k_s, rel=1e-4)
    assert ganser.velocity == pytest.approx(stokes * k1, rel=1e-4)


@pytest.mark.parametrize("diameter", [5e-5, 1e-4, 1e-3, 1e-2])
def test_sphere_on_the_standard_curve_matches_fluids_own_solver(diameter):
    # The same curve (Clift, Grace & Weber) solved by fluids.v_terminal (secant); below
    # Re = 0.01 fluids returns the Stokes velocity instead, so the sizes start above.
    fluid = air()
    result = terminal_velocity(_sphere(diameter), 2500.0, fluid, G, "standard-sphere")
    expected = v_terminal(diameter, 2500.0, fluid.density, fluid.viscosity, Method="Clift")
    assert result.velocity == pytest.approx(expected, rel=1e-6)


@pytest.mark.parametrize("law", list(LAWS))
@pytest.mark.parametrize("diameter", [3e-5, 3e-4, 3e-3])
def test_the_result_satisfies_the_force_balance(law, diameter):
    body = ellipsoid_descriptors(diameter, 0.7 * diameter, 0.4 * diameter)
    fluid = air(250.0, 50_000.0)
    density = 800.0
    r = terminal_velocity(body, density, fluid, G, law)
    weight = (density - fluid.density) * G * body.volume
    drag = 0.5 * fluid.density * r.velocity**2 * r.drag_coefficient * math.pi * (
        body.equivalent_diameter**2 / 4)  # fmt: skip
    assert drag == pytest.approx(weight, rel=1e-10)
    assert r.reynolds == pytest.approx(
        fluid.density * r.velocity * body.equivalent_diameter / fluid.viscosity, rel=1e-12
    )


def test_sphere_limits_of_both_laws_lie_below_the_standard_curve_near_re_100():
    # The published constants give each law a sphere curve of its own: 18 % (B&B) and
    # 26 % (Ganser) below the standard drag curve (Clift, Grace & Weber) at Re ≈ 100
    # (docs/settling.md).
    sphere = _sphere(1.0)
    standard = Clift(100.0)
    bb = LAWS["bagheri-bonadonna"].coefficient(100.0, sphere, 2.0)
    ganser = LAWS["ganser"].coefficient(100.0, sphere, 2.0)
    assert 1 - bb / standard == pytest.approx(0.18, abs=0.01)
    assert 1 - ganser / standard == pytest.approx(0.26, abs=0.01)
    # Where the curves meet: creeping flow (both laws are exactly 24/Re there).
    for law in (LAWS["bagheri-bonadonna"], LAWS["ganser"]):
        assert law.coefficient(1e-4, sphere, 2.0) == pytest.approx(24e4, rel=1e-3)


def test_a_body_lighter_than_the_liquid_rises():
    r = terminal_velocity(_sphere(0.01), 1240.0, named_fluid("glycerol"), G)
    assert r.velocity < 0
    assert any("rises" in n for n in r.notes)


def test_outside_the_laws_range_a_note_says_so():
    r = terminal_velocity(_sphere(0.5), 2500.0, air(), G, "bagheri-bonadonna")
    assert r.regime == "supercritical"
    assert any("sub-critical" in n for n in r.notes)
    inside = terminal_velocity(_sphere(1e-3), 2500.0, air(), G, "bagheri-bonadonna")
    assert inside.notes == ()


def test_regimes():
    assert [regime(x) for x in (0.01, 10.0, 1e4, 1e6)] == [
        "Stokes", "intermediate", "Newton", "supercritical"]  # fmt: skip


def test_fluids_by_name_and_their_errors():
    assert named_fluid("air").density == pytest.approx(1.204, rel=1e-3)
    assert named_fluid("air").viscosity == pytest.approx(1.813e-5, rel=1e-3)
    oil = named_fluid("silicone-oil-100cSt")
    assert oil.viscosity == pytest.approx(100e-6 * oil.density)
    assert named_fluid("Silicone 100").density == oil.density
    # Air density follows the ideal gas law in pressure.
    assert air(293.15, 50_000.0).density == pytest.approx(
        air().density * 50_000 / 101_325, rel=1e-12
    )
    with pytest.raises(ConfigError, match=r"unknown fluid 'honey'.*water"):
        named_fluid("honey")
    with pytest.raises(ConfigError, match="silicone oil of 1e\\+06 cSt"):
        named_fluid("silicone-oil-1000000cSt")
    with pytest.raises(ConfigError, match="temperature_K"):
        air(-3.0)
    with pytest.raises(ConfigError, match="unknown drag law 'stokes'"):
        drag_law("stokes")
    with pytest.raises(ScarletError, match="gravity"):
        terminal_velocity(_sphere(1e-3), 2500.0, air(), 0.0)
