"""Envelopes of a final sphere list: ours and SCARLET-1.0's sampled one.

Either code's aggregate can be measured in either envelope.

:func:`sphere_hull_volume`
    The ``"spheres"`` envelope: the convex hull of the spheres' surfaces, as the hull of
    :func:`~scarlet_spheres.body.envelope_directions` points on every sphere (the same
    points a build's ``spheres`` envelope uses).
:func:`sampled_hull_volume`
    The original's (``findPoints4ExternalSurface`` + ``convexHull``): the convex hull of
    10,000 points, each where a line from the spheres' volume-weighted centre of mass in
    a random direction (normalised normal deviates) leaves the outermost sphere it
    crosses. A sampled hull is smaller than the spheres' own and random: the same
    aggregate measured twice gives two porosities.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import ConvexHull

from scarlet_spheres.body import envelope_directions

#: Rays of the original's sampled envelope.
ORIGINAL_RAYS = 10_000
#: Directions of the coarse hull that culls spheres which cannot reach the fine one.
_CULL_DIRECTIONS = 64
#: Rays × spheres handled at once by :func:`ray_exit_points`.
_CHUNK = 4_000_000


def sphere_hull_volume(
    centres: np.ndarray, radii: np.ndarray, points_per_sphere: int = 768
) -> float:
    """Volume of the convex hull of the spheres (the ``"spheres"`` envelope).

    Spheres that cannot reach beyond a coarse hull (``_CULL_DIRECTIONS`` points per
    sphere, inscribed in the fine one) are dropped before the fine hull is taken, which
    leaves its volume unchanged.
    """
    centres = np.asarray(centres, dtype=float).reshape(-1, 3)
    radii = np.asarray(radii, dtype=float).reshape(-1)
    coarse_dirs = np.asarray(envelope_directions(_CULL_DIRECTIONS))
    coarse = ConvexHull((centres[:, None] + radii[:, None, None] * coarse_dirs).reshape(-1, 3))
    normals, offsets = coarse.equations[:, :3], -coarse.equations[:, 3]
    # A sphere matters only if it pokes out of some facet plane of the coarse hull (the
    # fine points lie within 1.01 r of the centre).
    reach = centres @ normals.T + 1.01 * radii[:, None] - offsets
    keep = (reach > 0.0).any(axis=1)
    directions = np.asarray(envelope_directions(points_per_sphere))
    points = centres[keep, None] + radii[keep, None, None] * directions
    return float(ConvexHull(points.reshape(-1, 3)).volume)


def ray_exit_points(
    centres: np.ndarray, radii: np.ndarray, origin: np.ndarray, directions: np.ndarray
) -> np.ndarray:
    """Where each line ``origin + t·d`` leaves the outermost sphere it crosses (largest t).

    A line that crosses no sphere is cast again from the sphere centre nearest the origin
    (as the original does); (M, 3) points.
    """
    centres = np.asarray(centres, dtype=float).reshape(-1, 3)
    radii = np.asarray(radii, dtype=float).reshape(-1)
    directions = np.asarray(directions, dtype=float).reshape(-1, 3)
    origin = np.asarray(origin, dtype=float).reshape(3)
    exits = _farthest_exits(centres, radii, origin, directions)
    missed = ~np.isfinite(exits)
    if missed.any():
        nearest = centres[np.argmin(np.linalg.norm(centres - origin, axis=1))]
        again = _farthest_exits(centres, radii, nearest, directions[missed])
        points = origin + exits[:, None] * directions
        points[missed] = nearest + again[:, None] * directions[missed]
        return points
    return origin + exits[:, None] * directions


def _farthest_exits(
    centres: np.ndarray, radii: np.ndarray, origin: np.ndarray, directions: np.ndarray
) -> np.ndarray:
    offsets = centres - origin
    squared = np.einsum("ij,ij->i", offsets, offsets)
    out = np.full(len(directions), -np.inf)
    step = max(1, _CHUNK // max(len(centres), 1))
    for first in range(0, len(directions), step):
        along = directions[first : first + step] @ offsets.T
        chord = radii**2 - (squared - along**2)
        exit_t = np.where(chord >= 0.0, along + np.sqrt(np.maximum(chord, 0.0)), -np.inf)
        out[first : first + step] = exit_t.max(axis=1)
    return np.where(np.isfinite(out), out, np.nan)


def sampled_hull_volume(
    centres: np.ndarray,
    radii: np.ndarray,
    rng: np.random.Generator,
    n_rays: int = ORIGINAL_RAYS,
) -> float:
    """Volume of SCARLET-1.0's sampled envelope of the spheres (see the module docstring).

    Parameters
    ----------
    centres, radii
        Every sphere of the aggregate.
    rng
        Random generator of the ray directions.
    n_rays
        Number of rays (the original: 10,000).
    """
    centres = np.asarray(centres, dtype=float).reshape(-1, 3)
    radii = np.asarray(radii, dtype=float).reshape(-1)
    weights = radii**3
    origin = (weights[:, None] * centres).sum(axis=0) / weights.sum()
    directions = rng.normal(size=(n_rays, 3))
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    return float(ConvexHull(ray_exit_points(centres, radii, origin, directions)).volume)
