"""Random directions and orientations for the placement algorithm (specification §3)."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation


def uniform_direction(rng: np.random.Generator) -> np.ndarray:
    """A unit vector uniformly distributed on the sphere."""
    while True:
        v = rng.standard_normal(3)
        norm = float(np.linalg.norm(v))
        if norm > 1e-12:
            return v / norm


def orthonormal_frame(axis: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors that complete ``axis`` (unit) to a right-handed frame."""
    helper = np.array([1.0, 0.0, 0.0]) if abs(axis[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    e1 = np.cross(axis, helper)
    e1 /= np.linalg.norm(e1)
    return e1, np.cross(axis, e1)


def cap_directions(
    axis: np.ndarray, aperture_deg: float, count: int, rng: np.random.Generator
) -> np.ndarray:
    """``count`` unit vectors uniform on the spherical cap of half-angle Ω about ``axis``.

    Uniform on the cap means cos θ uniform in [cos Ω, 1] and the azimuth uniform.
    Ω = 0 returns ``axis`` itself (still consuming the same random draws).
    """
    cos_min = np.cos(np.radians(aperture_deg))
    cos_theta = 1.0 - rng.random(count) * (1.0 - cos_min)
    phi = rng.random(count) * 2.0 * np.pi
    sin_theta = np.sqrt(np.clip(1.0 - cos_theta**2, 0.0, None))
    e1, e2 = orthonormal_frame(axis)
    dirs = (
        cos_theta[:, None] * axis
        + (sin_theta * np.cos(phi))[:, None] * e1
        + (sin_theta * np.sin(phi))[:, None] * e2
    )
    return dirs / np.linalg.norm(dirs, axis=1, keepdims=True)


def uniform_rotations(count: int, rng: np.random.Generator, groups: int = 1) -> np.ndarray:
    """``count`` rotation matrices uniform on SO(3) (scipy's ``Rotation.random``).

    ``Rotation.random`` normalises Gaussian quaternions drawn row by row, so with
    ``groups`` > 1 the ``groups × count`` matrices (G·count, 3, 3) are the same, from the
    same random numbers, as ``groups`` successive calls with ``count``.
    """
    return Rotation.random(groups * count, random_state=rng).as_matrix()


def _euler_fractions(
    count: int, rng: np.random.Generator, groups: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The three Euler angles' U(0, 1) draws (φ, ψ, θ rows of each group in turn)."""
    draws = rng.random((groups, 3, count))
    phi, psi, theta = (np.ascontiguousarray(draws[:, row]).reshape(-1) for row in range(3))
    return phi, psi, theta


def paper_rotations(count: int, rng: np.random.Generator, groups: int = 1) -> np.ndarray:
    """Rotations from the paper's Z–X–Z Euler angles, R = Rz(φ)·Rx(θ)·Rz(ψ).

    φ, ψ ~ U(0°, 360°) and θ ~ U(0°, 180°). This is *not* uniform on SO(3) (it
    over-samples orientations near θ = 0 and 180°); use it to reproduce the paper.
    ``groups``: as in :func:`uniform_rotations` (the angles of each group are drawn
    together: φ, ψ, θ of its ``count`` rotations in turn).
    """
    phi, psi, theta = _euler_fractions(count, rng, groups)
    # Upper-case "ZXZ" is scipy's intrinsic sequence: R = Rz(φ)·Rx(θ)·Rz(ψ).
    angles = np.column_stack([phi * 2 * np.pi, theta * np.pi, psi * 2 * np.pi])
    return Rotation.from_euler("ZXZ", angles).as_matrix()


def half_spin_rotations(count: int, rng: np.random.Generator, groups: int = 1) -> np.ndarray:
    """Rotations as SCARLET-1.0's figure scripts draw them (``objectRotated``).

    The angles φ ~ U(0°, 180°), θ ~ U(0°, 180°), ψ ~ U(0°, 360°) enter Goldstein's
    passive Z–X–Z matrix A = Rz(ψ)ᵀ·Rx(θ)ᵀ·Rz(φ)ᵀ, which the scripts apply to the body's
    points: the body is turned by A = Rz(−ψ)·Rx(−θ)·Rz(−φ), so its own spin (the first
    turn, about its z axis) covers half a turn and the rest is distributed as
    :func:`paper_rotations`' (not uniform on SO(3)). Same draws as
    :func:`paper_rotations`, the first row scaled to half a turn.
    """
    phi, psi, theta = _euler_fractions(count, rng, groups)
    angles = np.column_stack([-psi * 2 * np.pi, -theta * np.pi, -phi * np.pi])
    return Rotation.from_euler("ZXZ", angles).as_matrix()


def rotations(kind: str, count: int, rng: np.random.Generator, groups: int = 1) -> np.ndarray:
    """``count`` orientations: ``"uniform"`` on SO(3) or the paper's Z–X–Z sampling.

    ``"paper"``: :func:`paper_rotations`; ``"paper_half_spin"``: :func:`half_spin_rotations`.

    ``groups``: ``groups × count`` of them in one call, the same as ``groups`` successive
    calls (e.g. N_o orientations for each of the N_r rays of a cone).
    """
    if kind == "uniform":
        return uniform_rotations(count, rng, groups)
    if kind == "paper":
        return paper_rotations(count, rng, groups)
    if kind == "paper_half_spin":
        return half_spin_rotations(count, rng, groups)
    raise ValueError(f"unknown orientation sampling {kind!r}")
