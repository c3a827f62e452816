"""Closed-form geometry of sphere pairs, row-wise over arrays.

Closed-form geometry of sphere pairs: times of impact, gaps, transforms and the index
ranges of pairs, row-wise over arrays.

For a moving sphere (centre c, radius r₁) and a fixed one (p, r₂) the time of impact
along the unit direction d is the smallest t ≥ 0 with ‖c + t·d − p‖ = r₁ + r₂, a
quadratic (:func:`impact_times`). Every function here computes each row with the same
element-wise operations whatever the batch, so a candidate's numbers are the same bits
alone or among others (:mod:`scarlet_spheres.batched` relies on it).
"""

from __future__ import annotations

import numpy as np


def impact_times(
    offset: np.ndarray, reach: np.ndarray | float, direction: np.ndarray
) -> np.ndarray:
    """Times of impact of translating spheres, row-wise.

    Parameters
    ----------
    offset
        (n, 3) moving centre minus fixed centre, at t = 0 (or any (..., 3) shape).
    reach
        (n,) or scalar sum of the radii (the distance at which the pair touches);
        broadcast against the rows.
    direction
        Unit vector of motion of the moving spheres, (3,), or one per row, (n, 3)
        (broadcast against the rows).

    Returns
    -------
    numpy.ndarray
        (n,) (the shape of the rows) smallest t ≥ 0 with ``|offset + t·direction| =
        reach``: ``inf`` when the pair never touches (it misses, or moves apart), ``0``
        when it already touches or overlaps at t = 0.

    Notes
    -----
    Every row is computed with the same element-wise operations whatever the shape of
    ``direction``, so one candidate's impacts are the same bits alone or in a batch.
    """
    b = dot_rows(offset, direction)
    c = dot_rows(offset, offset) - np.asarray(reach) ** 2
    disc = b * b - c
    hit = (disc >= 0.0) & (b < 0.0) & (c > 0.0)
    with np.errstate(invalid="ignore", divide="ignore"):
        # c / (-b + sqrt(disc)) equals -b - sqrt(disc) without the cancellation.
        t = np.where(hit, c / (-b + np.sqrt(disc)), np.inf)
    return np.where(c <= 0.0, 0.0, t)


def dot_rows(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise dot products of (..., 3) arrays (broadcast), summed in a fixed order."""
    return a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1] + a[..., 2] * b[..., 2]


def sphere_gaps(offset: np.ndarray, reach: np.ndarray) -> np.ndarray:
    """Gaps ``|offset| − reach`` of sphere pairs (negative = penetration)."""
    return np.sqrt(dot_rows(offset, offset)) - reach


def crossing_floor(first: np.ndarray, second: np.ndarray) -> np.ndarray:
    """Lowest gap at which two spheres' surfaces still cross: −2·min(r₁, r₂).

    Below it one sphere lies entirely inside the other (d < |r₁ − r₂|).
    """
    return -2.0 * np.minimum(first, second)


def transform_points(
    points: np.ndarray, scale: float, rotation: np.ndarray, shift: np.ndarray
) -> np.ndarray:
    """``scale · rotation · x + shift`` for every point x.

    Parameters
    ----------
    points
        (K, 3) points.
    scale
        Scale factor.
    rotation, shift
        (3, 3) and (3,), or a batch of them, (M, 3, 3) and (M, 3).

    Returns
    -------
    numpy.ndarray
        (K, 3), or (M, K, 3) for a batch; the same bits for a transform alone or in a
        batch (element-wise operations in a fixed order).
    """
    scaled = scale * np.asarray(points, dtype=float)
    rotation = np.asarray(rotation, dtype=float)[..., None, :, :]
    return (
        scaled[:, 0, None] * rotation[..., 0]
        + scaled[:, 1, None] * rotation[..., 1]
        + scaled[:, 2, None] * rotation[..., 2]
        + np.asarray(shift, dtype=float)[..., None, :]
    )


def ranges(starts: np.ndarray, counts: np.ndarray) -> np.ndarray:
    """Concatenation of ``arange(s, s + n)`` for every (s, n)."""
    total = int(counts.sum())
    return np.repeat(starts - (np.cumsum(counts) - counts), counts) + np.arange(total)


def pair_ranges(
    start_a: np.ndarray, count_a: np.ndarray, start_b: np.ndarray, count_b: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """All index pairs (i, j) with i in range a and j in range b, for every range pair.

    Returns
    -------
    i, j, which
        The pairs and the range pair each comes from.
    """
    sizes = count_a * count_b
    local = ranges(np.zeros_like(sizes), sizes)
    which = np.repeat(np.arange(len(sizes)), sizes)
    width = count_b[which]
    return start_a[which] + local // width, start_b[which] + local % width, which
