"""SCARLET-1.0's overlap test, reference points and orientation draws as options of ours
(``[spheres] overlap_test``, ``[spheres] reference``, ``placement.orientation =
"paper_half_spin"``), checked against analytic cases and the original's own run.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from scarlet.config.build_config import BuildConfig
from scarlet.errors import ConfigError
from scarlet.growth.sampling import half_spin_rotations
from scarlet.placements import ShapeSpec
from scarlet.shapes.shape import load_shape
from scarlet.shapes.stored import stored_filling
from scarlet_spheres.backend import SphereBackend
from scarlet_spheres.body import sphere_centre_of_mass
from scarlet_spheres.clusters import MovingSpheres
from scarlet_spheres.contact import stepping_contact
from scarlet_spheres.sphere_set import SphereSet
from scarlet_validation.original_code import read_dump
from scarlet_validation.original_replay import fitted_pose, replay_misses

DATA = Path(__file__).resolve().parents[1] / "data"
X = np.array([1.0, 0.0, 0.0])
FINE = ShapeSpec("fine_ash", (("mesh", "scarlet-1.0"),))
COARSE = ShapeSpec("coarse_ash", (("mesh", "scarlet-1.0"),))


def _one_sphere_set(centre: list[float], radius: float) -> SphereSet:
    scene = SphereSet()
    scene.add(np.array([centre]), np.array([radius]), np.array([0, 1]))
    return scene


def _moving(centres: list[list[float]], radii: list[float]) -> MovingSpheres:
    return MovingSpheres(np.array(centres), np.array(radii), np.array([0, len(radii)]), -X)


@pytest.mark.parametrize(
    ("x", "radius", "penetrates", "crosses"),
    [
        (0.0, 1.0, True, False),  # concentric, inside
        (8.5, 1.0, True, False),  # inside, d = 8.5 < R − r = 9
        (9.5, 1.0, True, True),  # straddles the surface
        (10.5, 1.0, True, True),  # straddles from outside
        (11.5, 1.0, False, False),  # apart
        (0.5, 12.0, True, False),  # the fixed sphere inside the moving one
    ],
)
def test_surfaces_cross_misses_a_sphere_inside_another(x, radius, penetrates, crosses) -> None:
    scene = _one_sphere_set([0.0, 0.0, 0.0], 10.0)
    moving = _moving([[x, 0.0, 0.0]], [radius])
    assert scene.overlaps(moving, 0.0) is penetrates
    assert scene.overlaps(moving, 0.0, "surfaces_cross") is crosses


def test_surfaces_cross_is_the_intersection_circle_test_on_random_pairs() -> None:
    # countIntersections2020 counts a pair when its intersection circle's radius
    # a = √(4d²R² − (d² − r² + R²)²) / 2d is real.
    rng = np.random.default_rng(5)
    for _ in range(300):
        r, big = rng.uniform(0.2, 3.0, size=2)
        centre = rng.uniform(-4.0, 4.0, size=3)
        d = float(np.linalg.norm(centre))
        real = 4 * d * d * big * big - (d * d - r * r + big * big) ** 2 >= 0.0
        expected = bool(real and d < r + big)  # tangent pairs (a = 0) aside
        scene = _one_sphere_set([0.0, 0.0, 0.0], big)
        assert scene.overlaps(_moving([centre.tolist()], [r]), 0.0, "surfaces_cross") is expected


def test_stepping_search_stops_with_a_sphere_inside_under_surfaces_cross() -> None:
    # Two spheres of 0.1 in a row (A in front, B 0.3 behind) step into a sphere of 10:
    # from x = 11 (one size beyond the exit x = 10) the steps 0.42, 0.84 land A at 9.74,
    # fully inside (d < 9.9), with B straddling. Backing out by 0.001·m: with surfaces
    # crossing the body is free once B is out (x ≥ 9.8), at 9.74 + 0.066 = 9.806, A still
    # inside; with penetration only once A is out (x ≥ 10.1), at 9.74 + 0.378 = 10.118.
    scene = _one_sphere_set([0.0, 0.0, 0.0], 10.0)
    moving = _moving([[11.0, 0.0, 0.0], [11.3, 0.0, 0.0]], [0.1, 0.1])
    limits = (100.0, 1e-9, 1.0, 0.42, 0.001)
    kw = {"start": "ray_exit", "outward": "growing", "line_point": moving.centres[0]}
    crossing = stepping_contact(scene, moving, *limits, **kw, overlap="surfaces_cross")
    ours = stepping_contact(scene, moving, *limits, **kw)
    assert 11.0 - crossing.contact.travel == pytest.approx(9.806, abs=1e-9)
    assert 11.0 - ours.contact.travel == pytest.approx(10.118, abs=1e-9)
    assert crossing.contact.partners == ours.contact.partners == (0,)


def test_surfaces_cross_needs_the_stepping_search() -> None:
    with pytest.raises(ConfigError, match=r"overlap_test.*stepping"):
        SphereBackend.validate_options({"overlap_test": "surfaces_cross"})
    with pytest.raises(ConfigError, match="overlap_test"):
        SphereBackend.validate_options({"contact": "stepping", "overlap_test": "inside"})
    with pytest.raises(ConfigError, match="reference"):
        SphereBackend.validate_options({"reference": "hull"})


def test_sphere_centre_of_mass_is_the_volume_weighted_mean() -> None:
    centres = np.array([[0.0, 0.0, 0.0], [3.0, 0.0, 0.0]])
    # Volumes 1 : 8, so the centre is 8·3/9 along x.
    assert sphere_centre_of_mass(centres, np.array([1.0, 2.0])) == pytest.approx(
        [24.0 / 9.0, 0.0, 0.0]
    )


def test_sphere_centre_of_mass_is_the_originals_origin_for_its_core() -> None:
    # The original moves every shape's sphere centre of mass to the origin (center2Zero):
    # its core's spheres are ours, scaled to 40 µm, less our sphere centre of mass.
    dump = read_dump(DATA / "original_ej15_loose_seed1.mat")
    centres, radii = stored_filling(COARSE)
    scale = 40.0 / load_shape(COARSE).feret
    core = dump.owner == 0
    offset = sphere_centre_of_mass(centres, radii)
    assert np.linalg.norm(offset) == pytest.approx(3.76, abs=0.01)  # µm, at 157 µm
    assert dump.centres[core] == pytest.approx(scale * (centres - offset), abs=1e-9)
    assert dump.radii[core] == pytest.approx(scale * radii, rel=1e-12)


def test_search_as_coded_replays_the_originals_run_particle_by_particle() -> None:
    # Every particle of the original's EJ15 seed 1, started on the line from the core's
    # sphere centre of mass through its own (that line is its ray), with its orientation
    # and size, on the original's aggregate as it was: our search with the reference
    # point at the spheres' centre of mass lands where the original's did.
    misses = replay_misses(read_dump(DATA / "original_ej15_loose_seed1.mat"))
    assert len(misses) == 207
    assert misses.max() < 1e-6  # µm; the search's steps are ≥ 1e-4 µm


def test_half_spin_rotations_are_the_figure_scripts_euler_matrix() -> None:
    # objectRotated: the body's points are multiplied by Goldstein's passive Z–X–Z
    # matrix of φ ~ U(0°, 180°), θ ~ U(0°, 180°), ψ ~ U(0°, 360°).
    count = 400
    ours = half_spin_rotations(count, np.random.default_rng(3))
    draws = np.random.default_rng(3).random((1, 3, count))
    fi, psi, theta = draws[0, 0] * np.pi, draws[0, 1] * 2 * np.pi, draws[0, 2] * np.pi
    c, s = np.cos, np.sin
    a = np.empty((count, 3, 3))
    a[:, 0, 0] = c(psi) * c(fi) - c(theta) * s(fi) * s(psi)
    a[:, 0, 1] = c(psi) * s(fi) + c(theta) * c(fi) * s(psi)
    a[:, 0, 2] = s(psi) * s(theta)
    a[:, 1, 0] = -s(psi) * c(fi) - c(theta) * s(fi) * c(psi)
    a[:, 1, 1] = -s(psi) * s(fi) + c(theta) * c(fi) * c(psi)
    a[:, 1, 2] = c(psi) * s(theta)
    a[:, 2, 0] = s(theta) * s(fi)
    a[:, 2, 1] = -s(theta) * c(fi)
    a[:, 2, 2] = c(theta)
    assert ours == pytest.approx(a, abs=1e-12)
    spin = np.degrees(Rotation.from_matrix(ours).as_euler("ZXZ")[:, 2]) % 360.0
    assert spin.max() < 180.0  # the body's own spin: half a turn


def test_the_originals_run_spun_its_particles_over_half_a_turn() -> None:
    dump = read_dump(DATA / "original_ej15_loose_seed1.mat")
    base, base_radii = stored_filling(FINE)
    spins, tilts = [], []
    for i in range(1, dump.owner.max() + 1):
        mine = dump.owner == i
        _, rotation = fitted_pose(dump.centres[mine], dump.radii[mine], base, base_radii)
        angles = Rotation.from_matrix(rotation).as_euler("ZXZ")
        spins.append(np.degrees(angles[2]) % 360.0)
        tilts.append(abs(np.cos(angles[1])))
    assert max(spins) < 180.0
    # θ uniform, not uniform on SO(3): mean |cos θ| 2/π = 0.64, not 0.5.
    assert np.mean(tilts) == pytest.approx(2.0 / np.pi, abs=0.04)


def test_half_spin_is_a_placement_orientation_choice() -> None:
    doc = {
        "core": {"shape": "sphere", "size": 10.0},
        "coating": [{"shape": "sphere"}],
        "sizes": {"values": [2.0]},
        "placement": {"orientation": "paper_half_spin"},
    }
    assert BuildConfig.from_dict(doc).placement.orientation == "paper_half_spin"
    doc["placement"]["orientation"] = "half"
    with pytest.raises(ConfigError, match="orientation"):
        BuildConfig.from_dict(doc)
