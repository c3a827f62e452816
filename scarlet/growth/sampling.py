"""Random directions and orientations for the placement algorithm (specification §3)."""

from __future__ import annotations

import numpy as np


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
    """``count`` rotation matrices uniform on SO(3) (Shoemake's unit quaternions).

    With ``groups`` > 1, ``groups × count`` matrices (G·count, 3, 3): the same matrices,
    from the same random numbers, as ``groups`` successive calls with ``count``.
    """
    u1, u2, u3 = _per_group(rng.random((groups, 3, count)))
    a, b = np.sqrt(1.0 - u1), np.sqrt(u1)
    w = a * np.sin(2 * np.pi * u2)
    x = a * np.cos(2 * np.pi * u2)
    y = b * np.sin(2 * np.pi * u3)
    z = b * np.cos(2 * np.pi * u3)
    return quaternions_to_matrices(np.stack([w, x, y, z], axis=1))


def _per_group(draws: np.ndarray) -> tuple[np.ndarray, ...]:
    """Random numbers drawn as (G, k, count) — group by group, each group's k rows in
    turn — as k flat rows of G·count, group after group."""
    return tuple(np.ascontiguousarray(draws[:, row]).reshape(-1) for row in range(draws.shape[1]))


def quaternions_to_matrices(q: np.ndarray) -> np.ndarray:
    """Unit quaternions (N, 4) in (w, x, y, z) order to rotation matrices (N, 3, 3)."""
    w, x, y, z = q.T
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
            np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
            np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1),
        ],
        axis=1,
    )


def paper_rotations(count: int, rng: np.random.Generator, groups: int = 1) -> np.ndarray:
    """Rotations from the paper's Z–X–Z Euler angles, R = Rz(φ)·Rx(θ)·Rz(ψ).

    φ, ψ ~ U(0°, 360°) and θ ~ U(0°, 180°). This is *not* uniform on SO(3) (it
    over-samples orientations near θ = 0 and 180°); use it to reproduce the paper.
    ``groups``: as in :func:`uniform_rotations`.
    """
    phi, psi, theta = _per_group(rng.random((groups, 3, count)))
    phi, psi, theta = phi * 2 * np.pi, psi * 2 * np.pi, theta * np.pi
    return _rz(phi) @ _rx(theta) @ _rz(psi)


def _rz(angle: np.ndarray) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    out = np.zeros((len(angle), 3, 3))
    out[:, 0, 0], out[:, 0, 1], out[:, 1, 0], out[:, 1, 1] = c, -s, s, c
    out[:, 2, 2] = 1.0
    return out


def _rx(angle: np.ndarray) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    out = np.zeros((len(angle), 3, 3))
    out[:, 1, 1], out[:, 1, 2], out[:, 2, 1], out[:, 2, 2] = c, -s, s, c
    out[:, 0, 0] = 1.0
    return out


def rotations(kind: str, count: int, rng: np.random.Generator, groups: int = 1) -> np.ndarray:
    """``count`` orientations: ``"uniform"`` on SO(3) or the ``"paper"`` Z–X–Z sampling.

    ``groups``: ``groups × count`` of them in one call, the same as ``groups`` successive
    calls (e.g. N_o orientations for each of the N_r rays of a cone).
    """
    if kind == "uniform":
        return uniform_rotations(count, rng, groups)
    if kind == "paper":
        return paper_rotations(count, rng, groups)
    raise ValueError(f"unknown orientation sampling {kind!r}")
