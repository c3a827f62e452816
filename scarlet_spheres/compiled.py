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


def _place(scaled: np.ndarray, rotation: np.ndarray, shift: np.ndarray, out: np.ndarray) -> None:
    """:func:`scarlet_spheres.contact.transform_points` of pre-scaled points, into ``out``,
    operation for operation."""
    for k in range(scaled.shape[0]):
        for a in range(3):
            out[k, a] = (
                scaled[k, 0] * rotation[a, 0]
                + scaled[k, 1] * rotation[a, 1]
                + scaled[k, 2] * rotation[a, 2]
                + shift[a]
            )


def _first_impacts(
    scaled_centres: np.ndarray,
    radii: np.ndarray,
    scaled_bound_centre: np.ndarray,
    bound_radius: float,
    scaled_group_centre: np.ndarray,
    group_radius: np.ndarray,
    group_start: np.ndarray,
    group_count: np.ndarray,
    rotations: np.ndarray,
    starts: np.ndarray,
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
    m = starts.shape[0]
    n_bodies = body_radius.shape[0]
    n_moving = group_radius.shape[0]
    out = np.empty(m)
    lower = np.empty(n_bodies)
    near = np.empty(n_bodies, dtype=np.int64)
    centres = np.empty(scaled_centres.shape)
    group_centre = np.empty(scaled_group_centre.shape)
    bound_centre = np.empty((1, 3))
    for i in range(m):
        _place(scaled_centres, rotations[i], starts[i], centres)
        _place(scaled_group_centre, rotations[i], starts[i], group_centre)
        _place(scaled_bound_centre, rotations[i], starts[i], bound_centre)
        dx, dy, dz = directions[i, 0], directions[i, 1], directions[i, 2]
        cx, cy, cz = bound_centre[0, 0], bound_centre[0, 1], bound_centre[0, 2]
        n_near = 0
        for b in range(n_bodies):
            t = _impact(
                cx - body_centre[b, 0], cy - body_centre[b, 1], cz - body_centre[b, 2],
                bound_radius + body_radius[b] + margin, dx, dy, dz,
            )  # fmt: skip
            if t <= max_travel:  # the swept capsule reaches this body
                lower[n_near] = t
                near[n_near] = b
                n_near += 1
        best = np.inf
        # Bodies in order of their bound; their groups, the moving groups and the
        # sphere pairs while a bound can still beat the best impact found.
        for slot in np.argsort(lower[:n_near]):
            if lower[slot] > best:
                break
            b = near[slot]
            first, count = body_groups[b, 0], body_groups[b, 1]
            for g in range(first, first + count):
                reach = bound_radius + fixed_group_radius[g] + margin
                gx = fixed_group_centre[g, 0]
                gy = fixed_group_centre[g, 1]
                gz = fixed_group_centre[g, 2]
                if _impact(cx - gx, cy - gy, cz - gz, reach, dx, dy, dz) > best:
                    continue
                j0, j1 = fixed_group_start[g], fixed_group_start[g] + fixed_group_count[g]
                for h in range(n_moving):
                    t = _impact(
                        group_centre[h, 0] - gx, group_centre[h, 1] - gy, group_centre[h, 2] - gz,
                        group_radius[h] + fixed_group_radius[g] + margin, dx, dy, dz,
                    )  # fmt: skip
                    if t > best:
                        continue
                    for k in range(group_start[h], group_start[h] + group_count[h]):
                        for j in range(j0, j1):
                            t = _impact(
                                centres[k, 0] - fixed_centres[j, 0],
                                centres[k, 1] - fixed_centres[j, 1],
                                centres[k, 2] - fixed_centres[j, 2],
                                radii[k] + fixed_radii[j], dx, dy, dz,
                            )  # fmt: skip
                            if t < best:
                                best = t
        out[i] = best if best <= max_travel else np.inf
    return out


if numba is not None:
    _impact = numba.njit(cache=True, inline="always")(_impact)
    _place = numba.njit(cache=True)(_place)
    first_impacts: Any = numba.njit(cache=True)(_first_impacts)
else:
    first_impacts = None
