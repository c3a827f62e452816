"""Optional compiled kernel for the batched stepping search's overlap tests (numba).

:func:`overlaps` answers, for each candidate of a round of
:mod:`scarlet_spheres.batched_stepping`, whether it overlaps the aggregate at its
travel: the test of :meth:`SphereSet.overlaps
<scarlet_spheres.sphere_set.SphereSet.overlaps>` (bodies' bounding spheres, then groups',
then sphere pairs, each gap < 0, or with ``crossing`` only those whose surfaces cross,
gap ≥ −2·min(r₁, r₂)), with every gap computed by the same operations in the
same order as the numpy path (``np.linalg.norm`` sums x², y², z² from the left, as
:func:`~scarlet_spheres.impacts.dot_rows` does), so the answers are the same. It stops
at a candidate's first overlapping pair, where the numpy path evaluates them all.

Set ``SCARLET_NO_JIT=1`` to use the numpy path even when numba is installed.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from scarlet.runtime.jit import AVAILABLE, compiled

__all__ = ["overlaps"]


def _gap(dx: float, dy: float, dz: float, first: float, second: float) -> float:
    """``‖(dx, dy, dz)‖ − first − second``, summed as the numpy path does."""
    return (np.sqrt(dx * dx + dy * dy + dz * dz) - first) - second


def _overlaps(
    live: np.ndarray,
    travel: np.ndarray,
    crossing: bool,
    unit: np.ndarray,
    bound_centre: np.ndarray,
    bound_radius: float,
    group_centre: np.ndarray,
    group_radius: np.ndarray,
    group_start: np.ndarray,
    group_count: np.ndarray,
    centres: np.ndarray,
    radii: np.ndarray,
    near_start: np.ndarray,
    near_body: np.ndarray,
    body_centre: np.ndarray,
    body_radius: np.ndarray,
    body_groups: np.ndarray,
    fixed_group_centre: np.ndarray,
    fixed_group_radius: np.ndarray,
    fixed_group_start: np.ndarray,
    fixed_group_count: np.ndarray,
    fixed_centres: np.ndarray,
    fixed_radii: np.ndarray,
    out: np.ndarray,
) -> None:  # pragma: no cover - compiled
    """``out[n]``: whether candidate ``live[n]`` overlaps the aggregate at its travel.

    ``crossing``: count only pairs whose surfaces cross (a sphere inside another does
    not). Candidate i's fixed bodies are ``near_body[near_start[i]:near_start[i + 1]]``; the
    other arrays are those of :class:`scarlet_spheres.batched_stepping._Cone`.
    """
    for n in range(live.shape[0]):
        i = live[n]
        t = travel[i]
        sx, sy, sz = t * unit[i, 0], t * unit[i, 1], t * unit[i, 2]
        cx, cy, cz = bound_centre[i, 0] + sx, bound_centre[i, 1] + sy, bound_centre[i, 2] + sz
        hit = False
        for p in range(near_start[i], near_start[i + 1]):
            b = near_body[p]
            gap = _gap(body_centre[b, 0] - cx, body_centre[b, 1] - cy, body_centre[b, 2] - cz,
                       bound_radius, body_radius[b])  # fmt: skip
            if not gap < 0.0:
                continue
            for g in range(body_groups[b, 0], body_groups[b, 0] + body_groups[b, 1]):
                for h in range(group_radius.shape[0]):
                    gap = _gap(
                        (group_centre[i, h, 0] + sx) - fixed_group_centre[g, 0],
                        (group_centre[i, h, 1] + sy) - fixed_group_centre[g, 1],
                        (group_centre[i, h, 2] + sz) - fixed_group_centre[g, 2],
                        group_radius[h], fixed_group_radius[g],
                    )  # fmt: skip
                    if not gap < 0.0:
                        continue
                    j0, j1 = fixed_group_start[g], fixed_group_start[g] + fixed_group_count[g]
                    for k in range(group_start[h], group_start[h] + group_count[h]):
                        px = centres[i, k, 0] + sx
                        py = centres[i, k, 1] + sy
                        pz = centres[i, k, 2] + sz
                        for j in range(j0, j1):
                            reach = radii[k] + fixed_radii[j]
                            gap = _gap(px - fixed_centres[j, 0], py - fixed_centres[j, 1],
                                       pz - fixed_centres[j, 2], reach, 0.0)  # fmt: skip
                            if gap < 0.0 and (
                                not crossing or gap >= -2.0 * min(radii[k], fixed_radii[j])
                            ):
                                hit = True
                                break
                        if hit:
                            break
                    if hit:
                        break
                if hit:
                    break
            if hit:
                break
        out[n] = hit


if AVAILABLE:
    _gap = compiled(_gap, inline="always")
overlaps: Any = compiled(_overlaps)
