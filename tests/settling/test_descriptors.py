"""Shape descriptors against exact values: ellipsoids, a cube, two touching spheres."""

import math

import numpy as np
import pytest
import trimesh
from scipy import integrate
from scipy.spatial.transform import Rotation

from scarlet.errors import ScarletError
from scarlet.settling.descriptors import (
    envelope_descriptors,
    farthest_pair,
    mean_projected_area,
    principal_extents,
)
from scarlet.settling.ellipsoid import ellipsoid_descriptors, ellipsoid_surface_area


def _ellipsoid_points(a, b, c, rotation, n=20_000):
    """Dense points on the ellipsoid surface, its six axis tips included, rotated."""
    rng = np.random.default_rng(1)
    unit = rng.normal(size=(n, 3))
    unit /= np.linalg.norm(unit, axis=1)[:, None]
    unit = np.vstack([unit, np.eye(3), -np.eye(3)])
    return (unit * [a, b, c]) @ rotation.T


def test_ellipsoid_area_closed_form_matches_known_limits():
    assert ellipsoid_surface_area(2, 2, 2) == pytest.approx(16 * math.pi)
    # Prolate spheroid a > b = c: 2πb² (1 + a/(b e) asin e), e² = 1 − b²/a².
    a, b = 3.0, 1.0
    e = math.sqrt(1 - b * b / (a * a))
    prolate = 2 * math.pi * b * b * (1 + a / (b * e) * math.asin(e))
    assert ellipsoid_surface_area(a, b, b) == pytest.approx(prolate, rel=1e-12)
    # Oblate spheroid a = b > c: 2πa² (1 + (1 − e²)/e atanh e), e² = 1 − c²/a².
    a, c = 2.0, 0.5
    e = math.sqrt(1 - c * c / (a * a))
    oblate = 2 * math.pi * a * a * (1 + (1 - e * e) / e * math.atanh(e))
    assert ellipsoid_surface_area(a, a, c) == pytest.approx(oblate, rel=1e-12)


@pytest.mark.parametrize("axes", [(5.0, 3.0, 1.0), (4.0, 4.0, 2.0), (2.0, 1.0, 1.0)])
def test_ellipsoid_descriptors_match_the_closed_forms_in_any_orientation(axes):
    rotation = Rotation.random(random_state=7).as_matrix()
    found = envelope_descriptors(_ellipsoid_points(*axes, rotation))
    exact = ellipsoid_descriptors(*axes)
    # The tips are exact; the hull of 20,000 surface points is slightly inside.
    assert found.length == pytest.approx(exact.length, rel=1e-9)
    assert found.width == pytest.approx(exact.width, rel=4e-3)
    assert found.thickness == pytest.approx(exact.thickness, rel=4e-3)
    assert found.volume == pytest.approx(exact.volume, rel=4e-3)
    assert found.surface_area == pytest.approx(exact.surface_area, rel=4e-3)
    assert found.sphericity == pytest.approx(exact.sphericity, rel=4e-3)
    assert found.elongation == pytest.approx(axes[1] / axes[0], rel=4e-3)
    assert found.flatness == pytest.approx(axes[2] / axes[1], rel=4e-3)


def test_cube_extents_are_the_diagonal_the_hexagon_diameter_and_its_width():
    side = 2.0
    rotation = Rotation.random(random_state=3).as_matrix()
    cube = trimesh.creation.box((side, side, side))
    found = envelope_descriptors(cube.vertices @ rotation.T)
    # Seen along its diagonal (L = s√3) a cube is a regular hexagon of circumradius
    # s·√(2/3): its diameter is I = 2s·√(2/3) and its width across flats S = s√2.
    assert found.length == pytest.approx(side * math.sqrt(3), rel=1e-12)
    assert found.width == pytest.approx(2 * side * math.sqrt(2 / 3), rel=1e-12)
    assert found.thickness == pytest.approx(side * math.sqrt(2), rel=1e-12)
    assert found.volume == pytest.approx(side**3, rel=1e-12)
    assert found.surface_area == pytest.approx(6 * side**2, rel=1e-12)
    assert found.projected_area == pytest.approx(1.5 * side**2, rel=1e-12)
    assert found.sphericity == pytest.approx(math.pi ** (1 / 3) * 6 ** (2 / 3) / 6, rel=1e-12)


def test_farthest_pair_is_the_brute_force_maximum():
    pts = np.random.default_rng(0).normal(size=(1500, 3))
    i, j, distance = farthest_pair(pts)
    d = np.linalg.norm(pts[:, None] - pts[None], axis=2)
    assert distance == pytest.approx(d.max(), rel=1e-12)
    assert {i, j} == set(np.unravel_index(np.argmax(d), d.shape))


def test_extents_are_ordered_for_random_bodies():
    rng = np.random.default_rng(5)
    for _ in range(5):
        length, width, thickness = principal_extents(rng.normal(size=(200, 3)) * [3, 2, 1])
        assert length >= width >= thickness > 0


def test_flat_points_are_refused_with_a_message():
    square = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]], dtype=float)
    with pytest.raises(ScarletError, match="no volume"):
        envelope_descriptors(square)


def test_sampled_shadow_of_a_convex_body_is_cauchys_quarter_of_its_area():
    box = trimesh.creation.box((3.0, 2.0, 1.0))
    area, error = mean_projected_area([box], n_directions=32, resolution=120)
    assert area == pytest.approx(box.area / 4, abs=2 * error + 0.01 * box.area / 4)


def test_sampled_shadow_of_two_touching_spheres_matches_the_orientation_integral():
    # Two unit spheres in contact, seen at angle θ to their axis: two unit discs whose
    # centres are 2 sin θ apart; the overlap of the discs is subtracted once.
    spheres = [trimesh.creation.icosphere(4).apply_translation([s, 0, 0]) for s in (-1, 1)]

    def shadow(theta):
        d = 2 * math.sin(theta)
        lens = 2 * math.acos(d / 2) - 0.5 * d * math.sqrt(4 - d * d) if d < 2 else 0.0
        return 2 * math.pi - lens

    exact = integrate.quad(lambda t: shadow(t) * math.sin(t), 0, math.pi / 2)[0]
    area, error = mean_projected_area(spheres, n_directions=48, resolution=120)
    assert area == pytest.approx(exact, abs=2 * error + 0.01 * exact)
    assert area < 2 * math.pi  # less than two separate shadows: the overlap counts once
