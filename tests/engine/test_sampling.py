"""Random directions and orientations: distributions and determinism."""

import numpy as np
import pytest

from scarlet.growth.sampling import (
    cap_directions,
    paper_rotations,
    rotations,
    uniform_direction,
    uniform_rotations,
)


def test_uniform_direction_is_unit_and_isotropic():
    rng = np.random.default_rng(0)
    dirs = np.array([uniform_direction(rng) for _ in range(4000)])
    assert np.allclose(np.linalg.norm(dirs, axis=1), 1.0)
    # Mean of an isotropic distribution is 0; each coordinate² averages 1/3.
    assert np.all(np.abs(dirs.mean(axis=0)) < 0.05)
    assert np.allclose((dirs**2).mean(axis=0), 1 / 3, atol=0.03)


@pytest.mark.parametrize("aperture", [0.0, 1.0, 30.0, 90.0, 180.0])
def test_cap_directions_stay_in_the_cap_and_are_uniform(aperture):
    rng = np.random.default_rng(1)
    axis = np.array([1.0, 2.0, -2.0]) / 3.0
    dirs = cap_directions(axis, aperture, 5000, rng)
    cos = dirs @ axis
    cos_min = np.cos(np.radians(aperture))
    assert np.all(cos >= cos_min - 1e-12)
    # Uniform on the cap: cos θ is uniform on [cos Ω, 1], so its mean is the midpoint.
    if aperture > 0:
        assert abs(cos.mean() - (1 + cos_min) / 2) < 0.02 * (1 - cos_min) + 1e-9
    else:
        assert np.allclose(dirs, axis)


def test_uniform_rotations_are_proper_and_uniform():
    rng = np.random.default_rng(2)
    mats = uniform_rotations(5000, rng)
    assert np.allclose(mats @ mats.transpose(0, 2, 1), np.eye(3), atol=1e-12)
    assert np.allclose(np.linalg.det(mats), 1.0)
    # For Haar-uniform rotations, E[R] = 0 and the image of a fixed axis is isotropic.
    assert np.abs(mats.mean(axis=0)).max() < 0.04
    z = mats[:, :, 2]
    assert np.allclose((z**2).mean(axis=0), 1 / 3, atol=0.03)


def test_paper_rotations_are_rotations_but_not_uniform():
    rng = np.random.default_rng(3)
    mats = paper_rotations(20000, rng)
    assert np.allclose(np.linalg.det(mats), 1.0)
    # θ ~ U(0, π) puts the rotated z axis near the poles more often than uniform:
    # E[cos² θ] = 1/2 for θ uniform in angle, versus 1/3 for a uniform rotation.
    cos_theta = mats[:, 2, 2]
    assert abs((cos_theta**2).mean() - 0.5) < 0.02


def test_paper_rotations_are_the_explicit_z_x_z_product():
    # The angles are drawn as before (φ, ψ, θ per group); scipy's intrinsic "ZXZ" must
    # give R = Rz(φ)·Rx(θ)·Rz(ψ), written out here element by element.
    count = 50
    draws = np.random.default_rng(4).random((3, count))
    phi, psi, theta = draws[0] * 2 * np.pi, draws[1] * 2 * np.pi, draws[2] * np.pi
    expected = _rz(phi) @ _rx(theta) @ _rz(psi)
    assert np.allclose(paper_rotations(count, np.random.default_rng(4)), expected, atol=1e-14)


def _rz(angle: np.ndarray) -> np.ndarray:
    c, s, zero, one = np.cos(angle), np.sin(angle), np.zeros_like(angle), np.ones_like(angle)
    return np.stack([[c, -s, zero], [s, c, zero], [zero, zero, one]]).transpose(2, 0, 1)


def _rx(angle: np.ndarray) -> np.ndarray:
    c, s, zero, one = np.cos(angle), np.sin(angle), np.zeros_like(angle), np.ones_like(angle)
    return np.stack([[one, zero, zero], [zero, c, -s], [zero, s, c]]).transpose(2, 0, 1)


def test_same_seed_same_draws():
    a = rotations("uniform", 5, np.random.default_rng(7))
    b = rotations("uniform", 5, np.random.default_rng(7))
    assert np.array_equal(a, b)
    with pytest.raises(ValueError):
        rotations("bogus", 1, np.random.default_rng(0))


@pytest.mark.parametrize("kind", ["uniform", "paper"])
def test_a_cone_of_orientations_in_one_call_is_the_ray_by_ray_draw(kind):
    # The engine draws N_o orientations for each of N_r rays in one call: the same
    # matrices, bit for bit, and the same stream after it, as N_r calls (same seeds ->
    # same aggregates).
    one_call, ray_by_ray = np.random.default_rng(11), np.random.default_rng(11)
    batch = rotations(kind, 10, one_call, groups=30)
    rays = np.concatenate([rotations(kind, 10, ray_by_ray) for _ in range(30)])
    assert batch.shape == (300, 3, 3)
    assert np.array_equal(batch, rays)
    assert one_call.random() == ray_by_ray.random()
