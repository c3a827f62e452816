"""Optional compiled kernel for the batched first-impact search (numba).

When numba is installed (``pip install "scarlet[fast]"``), :func:`first_impacts` finds
the first time of impact of every candidate of a batch with a compiled best-first
search: one heap of lower bounds per candidate holds fixed bodies, their groups and
pairs of a moving and a fixed group, and the lowest is expanded (a group pair: its
sphere pairs solved) until it is above the best impact found, so that the pairs near
the contact are solved first and few others are. Given a travel limit per candidate (the
caller's candidate bound), a candidate stops as soon as it has an impact before it. The
impact of a sphere pair is computed with exactly the operations of
:func:`scarlet_spheres.impacts.impact_times` (no fused or reordered arithmetic), and the
minimum over the pairs does not depend on their order, so the travels are the same bits
as the pure-numpy search, which stays the reference: it refines the few candidates that
can still win and is what runs without numba.

Set ``SCARLET_NO_JIT=1`` to use the pure-numpy path even when numba is installed.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from scarlet.runtime.jit import AVAILABLE, compiled

__all__ = ["AVAILABLE", "first_impacts"]


def _impact(
    ox: float, oy: float, oz: float, reach: float, dx: float, dy: float, dz: float
) -> float:
    """One row of :func:`scarlet_spheres.impacts.impact_times`, operation for operation."""
    b = ox * dx + oy * dy + oz * dz
    c = ox * ox + oy * oy + oz * oz - reach * reach
    if c <= 0.0:
        return 0.0
    disc = b * b - c
    if disc >= 0.0 and b < 0.0:
        return c / (-b + np.sqrt(disc))
    return np.inf


def _place(scaled: np.ndarray, rotation: np.ndarray, shift: np.ndarray, out: np.ndarray) -> None:
    """Transform pre-scaled points into ``out``.

    :func:`scarlet_spheres.impacts.transform_points` of pre-scaled points, into ``out``,
    operation for operation.
    """
    for k in range(scaled.shape[0]):
        for a in range(3):
            out[k, a] = (
                scaled[k, 0] * rotation[a, 0]
                + scaled[k, 1] * rotation[a, 1]
                + scaled[k, 2] * rotation[a, 2]
                + shift[a]
            )


def _put(keys: np.ndarray, items: np.ndarray, at: int, key: float, item: int) -> None:
    """Write one heap entry."""
    keys[at] = key
    items[at] = item


def _push(keys: np.ndarray, items: np.ndarray, size: int, key: float, item: int) -> int:
    """Push ``item`` with ``key`` onto a binary min-heap; return the new size.

    Push ``item`` with ``key`` onto the binary min-heap in ``keys``/``items`` (its first
    ``size`` entries); return the new size.
    """
    at = size
    while at > 0 and keys[(at - 1) >> 1] > key:  # move the larger parents down
        _put(keys, items, at, keys[(at - 1) >> 1], items[(at - 1) >> 1])
        at = (at - 1) >> 1
    _put(keys, items, at, key, item)
    return size + 1


def _pop(keys: np.ndarray, items: np.ndarray, size: int) -> int:
    """Remove the top of the heap (``keys[0]``, ``items[0]``); return the new size."""
    size -= 1
    key, item = keys[size], items[size]
    at, child = 0, 1
    while child < size:  # move the smaller children up
        if child + 1 < size and keys[child + 1] < keys[child]:
            child += 1
        if keys[child] >= key:
            break
        _put(keys, items, at, keys[child], items[child])
        at, child = child, 2 * child + 1
    _put(keys, items, at, key, item)
    return size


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
    limits: np.ndarray,
    travel: np.ndarray,
    cut: np.ndarray,
    first: int,
    last: int,
) -> None:  # pragma: no cover - compiled
    """The first impact of candidates ``first`` to ``last − 1``.

    Candidates ``first`` to ``last − 1``: each one's first impact into ``travel``
    (``inf`` for a miss), or, once an impact before ``limits[i]`` is found, that impact
    with ``cut[i]`` set (the candidate cannot win; NaN limits cut nothing).

    One best-first search per candidate over a heap of lower bounds: fixed bodies (their
    bounding spheres against the moving one's), then their groups, then pairs of a
    moving and a fixed group, whose sphere pairs are solved; it ends when the lowest
    bound left is above the best impact.
    """
    n_bodies = body_radius.shape[0]
    n_groups = fixed_group_radius.shape[0]
    n_moving = group_radius.shape[0]
    # Heap items: body b, fixed group n_bodies + g, group pair pairs + h·n_groups + g.
    pairs = n_bodies + n_groups
    keys = np.empty(n_bodies + n_groups * (n_moving + 1))
    items = np.empty(keys.shape[0], dtype=np.int64)
    centres = np.empty(scaled_centres.shape)
    group_centre = np.empty(scaled_group_centre.shape)
    bound_centre = np.empty((1, 3))
    for i in range(first, last):
        _place(scaled_centres, rotations[i], starts[i], centres)
        _place(scaled_group_centre, rotations[i], starts[i], group_centre)
        _place(scaled_bound_centre, rotations[i], starts[i], bound_centre)
        dx, dy, dz = directions[i, 0], directions[i, 1], directions[i, 2]
        cx, cy, cz = bound_centre[0, 0], bound_centre[0, 1], bound_centre[0, 2]
        size = 0
        for b in range(n_bodies):
            t = _impact(
                cx - body_centre[b, 0], cy - body_centre[b, 1], cz - body_centre[b, 2],
                bound_radius + body_radius[b] + margin, dx, dy, dz,
            )  # fmt: skip
            if t <= max_travel:  # the swept capsule reaches this body
                size = _push(keys, items, size, t, b)
        best, limit = np.inf, limits[i]
        while size > 0 and keys[0] <= best and not best < limit:
            item = items[0]
            size = _pop(keys, items, size)
            if item < n_bodies:
                for g in range(body_groups[item, 0], body_groups[item, 0] + body_groups[item, 1]):
                    t = _impact(
                        cx - fixed_group_centre[g, 0], cy - fixed_group_centre[g, 1],
                        cz - fixed_group_centre[g, 2],
                        bound_radius + fixed_group_radius[g] + margin, dx, dy, dz,
                    )  # fmt: skip
                    if t <= best:
                        size = _push(keys, items, size, t, n_bodies + g)
            elif item < pairs:
                g = item - n_bodies
                gx, gy, gz = (
                    fixed_group_centre[g, 0],
                    fixed_group_centre[g, 1],
                    fixed_group_centre[g, 2],
                )
                for h in range(n_moving):
                    t = _impact(
                        group_centre[h, 0] - gx, group_centre[h, 1] - gy, group_centre[h, 2] - gz,
                        group_radius[h] + fixed_group_radius[g] + margin, dx, dy, dz,
                    )  # fmt: skip
                    if t <= best:
                        size = _push(keys, items, size, t, pairs + h * n_groups + g)
            else:
                h, g = divmod(item - pairs, n_groups)
                j0, j1 = fixed_group_start[g], fixed_group_start[g] + fixed_group_count[g]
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
        cut[i] = best < limit
        travel[i] = best if best <= max_travel else np.inf


if AVAILABLE:
    _impact = compiled(_impact, inline="always")
    _place = compiled(_place)
    _put = compiled(_put, inline="always")
    _push = compiled(_push)
    _pop = compiled(_pop)
first_impacts: Any = compiled(_first_impacts)
