"""Optional compiled kernel for the batched first-impact search (numba).

When numba is installed (``pip install "scarlet[fast]"``), :func:`first_impacts` finds
the first time of impact of every candidate of a batch with a compiled best-first
search: bodies in order of their bounding-sphere bound, and, while a bound can still
beat the best impact found, fixed groups, moving groups and sphere pairs. The impact of
a sphere pair is computed with exactly the operations of
:func:`scarlet_spheres.contact.impact_times` (no fused or reordered arithmetic), so the
travels are the same bits as the pure-numpy search, which stays the reference: it
refines the few candidates that can still win and is what runs without numba.

Set ``SCARLET_NO_JIT=1`` to use the pure-numpy path even when numba is installed.
"""

from __future__ import annotations

import os
from typing import Any

import numpy as np

try:
    if os.environ.get("SCARLET_NO_JIT"):
        raise ImportError("disabled by SCARLET_NO_JIT")
    import numba
except ImportError:  # pragma: no cover - depends on the environment
    numba = None

#: True when the compiled kernel is in use.
AVAILABLE = numba is not None


def _impact(
    ox: float, oy: float, oz: float, reach: float, dx: float, dy: float, dz: float
) -> float:
    """One row of :func:`scarlet_spheres.contact.impact_times`, operation for operation."""
    b = ox * dx + oy * dy + oz * dz
    c = ox * ox + oy * oy + oz * oz - reach * reach
    if c <= 0.0:
        return 0.0
    disc = b * b - c
    if disc >= 0.0 and b < 0.0:
        return c / (-b + np.sqrt(disc))
    return np.inf


def _first_impacts(
    centres: np.ndarray,
    radii: np.ndarray,
    bound_centre: np.ndarray,
    bound_radius: float,
    group_centre: np.ndarray,
    group_radius: np.ndarray,
    group_start: np.ndarray,
    group_count: np.ndarray,
    directions: np.ndarray,
    fixed_centres: np.ndarray,
    fixed_radii: np.ndarray,
    body_centre: np.ndarray,
    body_radius: np.ndarray,
    body_groups: np.ndarray,
    fixed_group_centre: np.ndarray,
    fixed_group_radius: np.ndarray,
    fixed_group_start: np.ndarray,
    fixed_group_count: np.ndarray,
    max_travel: float,
    margin: float,
) -> np.ndarray:  # pragma: no cover - compiled
    m = centres.shape[0]
    n_bodies = body_radius.shape[0]
    n_moving = group_radius.shape[0]
    out = np.empty(m)
    lower = np.empty(n_bodies)
    for i in range(m):
        dx, dy, dz = directions[i, 0], directions[i, 1], directions[i, 2]
        cx, cy, cz = bound_centre[i, 0], bound_centre[i, 1], bound_centre[i, 2]
        for b in range(n_bodies):
            lower[b] = _impact(
                cx - body_centre[b, 0], cy - body_centre[b, 1], cz - body_centre[b, 2],
                bound_radius + body_radius[b] + margin, dx, dy, dz,
            )  # fmt: skip
        order = np.argsort(lower)
        best = np.inf
        for b in order:
            if lower[b] > best or lower[b] > max_travel:
                break
            first, count = body_groups[b, 0], body_groups[b, 1]
            for g in range(first, first + count):
                reach = bound_radius + fixed_group_radius[g] + margin
                gx = fixed_group_centre[g, 0]
                gy = fixed_group_centre[g, 1]
                gz = fixed_group_centre[g, 2]
                if _impact(cx - gx, cy - gy, cz - gz, reach, dx, dy, dz) > best:
                    continue
                for h in range(n_moving):
                    t = _impact(
                        group_centre[i, h, 0] - gx, group_centre[i, h, 1] - gy,
                        group_centre[i, h, 2] - gz,
                        group_radius[h] + fixed_group_radius[g] + margin, dx, dy, dz,
                    )  # fmt: skip
                    if t > best:
                        continue
                    k0, k1 = group_start[h], group_start[h] + group_count[h]
                    j0, j1 = fixed_group_start[g], fixed_group_start[g] + fixed_group_count[g]
                    for k in range(k0, k1):
                        for j in range(j0, j1):
                            t = _impact(
                                centres[i, k, 0] - fixed_centres[j, 0],
                                centres[i, k, 1] - fixed_centres[j, 1],
                                centres[i, k, 2] - fixed_centres[j, 2],
                                radii[k] + fixed_radii[j], dx, dy, dz,
                            )  # fmt: skip
                            if t < best:
                                best = t
        out[i] = best if best <= max_travel else np.inf
    return out


if numba is not None:
    _impact = numba.njit(cache=True, inline="always")(_impact)
    first_impacts: Any = numba.njit(cache=True)(_first_impacts)
else:
    first_impacts = None
