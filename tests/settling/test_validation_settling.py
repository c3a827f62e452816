"""The validation family ``settling``: its references and its non-build rows."""

import math

import pytest

from scarlet_validation.settling import descriptor_rows, sphere_rows, spheroid_rows
from scarlet_validation.spheroid_stokes import (
    random_orientation_velocity_ratio,
    spheroid_resistances,
)
from scarlet_validation.suite import CASES


def test_spheroid_resistances_reach_the_sphere_and_the_disc():
    for ratio in (1.0 + 1e-6, 1.0 - 1e-6):
        along, across = spheroid_resistances(ratio, 1.0)
        assert along == pytest.approx(6 * math.pi, rel=1e-5)
        assert across == pytest.approx(6 * math.pi, rel=1e-5)
    along, across = spheroid_resistances(1e-9, 1.0)  # a disc of radius 1
    assert along == pytest.approx(16.0, rel=1e-6)  # broadside
    assert across == pytest.approx(32.0 / 3.0, rel=1e-6)  # edgewise
    assert random_orientation_velocity_ratio(1.0, 1.0) == pytest.approx(1.0)
    # A non-sphere falls slower than the sphere of its volume.
    assert random_orientation_velocity_ratio(3.0, 1.0) < 1.0
    assert random_orientation_velocity_ratio(1.0 / 3.0, 1.0) < 1.0


def test_the_family_is_in_the_suite_and_its_checks_pass():
    assert "settling" in CASES
    rows = sphere_rows() + spheroid_rows() + descriptor_rows()
    assert not [r.case for r in rows if r.failed]
    # The documented finding: both sphere limits below the standard curve at Re = 100.
    at_100 = {r.setting: r.value for r in rows if r.case.endswith("Re = 100")}
    assert at_100["bagheri-bonadonna"] == pytest.approx(0.82, abs=0.01)
    assert at_100["ganser"] == pytest.approx(0.74, abs=0.01)
    # The spheroid rows are measurements (findings about the laws), never failures.
    spheroids = [r for r in rows if "spheroid" in r.case]
    assert len(spheroids) == 12 and all(r.measured_only and r.passed for r in spheroids)
    # Bagheri & Bonadonna's Stokes factor follows exact prolate spheroids within 1 %.
    prolate = [r for r in rows if r.case.startswith("prolate") and r.setting != "ganser"]
    assert prolate and all(abs(r.error) < 0.01 * r.expected for r in prolate)
