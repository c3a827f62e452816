"""A shape's sphere composite (the sphere backend's body) and the body placed or moving.

:class:`SphereBody` is the type the scene, the contact searches and the backend share;
it lives here, below all of them, so that none imports another for it.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field
from functools import cached_property
from typing import TYPE_CHECKING

import numpy as np
from scipy.spatial import ConvexHull

from scarlet_spheres.clusters import ClusterBounds, MovingSpheres, group_spheres
from scarlet_spheres.impacts import dot_rows, transform_points
from scarlet_spheres.packing import fibonacci_sphere

if TYPE_CHECKING:
    from scarlet.placements import Placement
    from scarlet.shapes.facts import Shape


def _mean_width(hull: ConvexHull) -> float:
    """Mean width of a convex polytope: Σ over edges of length × exterior angle / (4π)."""
    triangles = hull.simplices
    edges = np.sort(triangles[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1)
    face = np.repeat(np.arange(len(triangles)), 3)
    order = np.lexsort((edges[:, 1], edges[:, 0]))
    # On a closed triangulated surface every edge is shared by exactly two triangles.
    first, second = order[0::2], order[1::2]
    normals = hull.equations[:, :3]
    cosine = np.einsum("ij,ij->i", normals[face[first]], normals[face[second]])
    angle = np.arccos(np.clip(cosine, -1.0, 1.0))
    points = hull.points[edges[first]]
    length = np.linalg.norm(points[:, 0] - points[:, 1], axis=1)
    return float((length * angle).sum() / (4.0 * np.pi))


@functools.lru_cache(maxsize=8)
def envelope_directions(count: int) -> np.ndarray:
    """Unit points for sphere envelopes: a Fibonacci lattice scaled slightly outward.

    Unit points for sphere envelopes: a Fibonacci lattice of ``count`` points, scaled
    slightly outward (read-only array).

    The hull of points *on* a sphere falls short of the sphere; for two equal touching
    spheres and 768 points the porosity comes out 0.1956 instead of 0.2. Scaling the
    lattice so that its polytope has the ball's volume over-corrects where the hull is
    flat (porosity 0.2007), scaling it to the ball's mean width under-corrects (0.1984).
    The mean of the two factors (1.0020 for 768 points) is used: then two touching
    spheres give 0.2 within 0.0005 and the hull of a 2×2×2 block of spheres is within
    0.04 % of its exact volume, whatever the orientations.
    """
    lattice = fibonacci_sphere(count)
    hull = ConvexHull(lattice)
    by_volume = (4.0 / 3.0 * np.pi / hull.volume) ** (1.0 / 3.0)
    by_width = 2.0 / _mean_width(hull)
    points = lattice * (0.5 * (by_volume + by_width))
    points.flags.writeable = False
    return points


@dataclass(frozen=True, eq=False)
class SphereBody:
    """A shape and its sphere composite (shape frame, at the shape's loaded scale).

    Attributes
    ----------
    shape
        The shape.
    centres, radii
        Its spheres, (K, 3) and (K,), ordered by spatial group.
    group_starts
        (G + 1,) offsets of the contiguous sphere groups used for culling
        (:func:`scarlet_spheres.clusters.group_spheres`).
    volume_fraction
        Volume of the spheres over the mesh volume.
    n_packed
        Spheres packed before an ``outer_only`` selection (N_sp, or fewer if the solid
        filled up first).
    envelope_points_per_sphere
        Points per sphere of the "spheres" envelope.
    reference
        The body's reference point in the shape frame (``[spheres] reference``): the
        origin (the mesh's centre of mass) or :func:`sphere_centre_of_mass`.
    """

    shape: Shape
    centres: np.ndarray
    radii: np.ndarray
    group_starts: np.ndarray
    volume_fraction: float
    n_packed: int
    envelope_points_per_sphere: int
    reference: np.ndarray = field(default_factory=lambda: np.zeros(3))

    @cached_property
    def bounds(self) -> ClusterBounds:
        """Bounding spheres of the groups and of the body, in the shape frame."""
        return ClusterBounds.of(self.centres, self.radii, self.group_starts)

    @cached_property
    def envelope(self) -> np.ndarray:
        """Shape-frame points whose hull is the body's "spheres" envelope.

        :func:`envelope_directions` points around every sphere, reduced to the vertices of
        their convex hull (the only ones that matter for the hull of any set of placed
        copies, since placements are similarity transforms).
        """
        unit = envelope_directions(self.envelope_points_per_sphere)
        points = (self.centres[:, None, :] + self.radii[:, None, None] * unit[None]).reshape(-1, 3)
        return points[ConvexHull(points).vertices]


@dataclass(frozen=True, eq=False)
class ClusterSphereBody(SphereBody):
    """A cluster's sphere composite: its members' spheres as placed, and the members.

    The spheres are grouped as any body's (:func:`~scarlet_spheres.clusters.group_spheres`
    over the whole cluster), so culling sees compact groups, not one bound of the whole.

    Attributes
    ----------
    members
        Each member's body and its placement in the cluster frame.
    """

    members: tuple[tuple[SphereBody, Placement], ...] = ()

    @cached_property
    def envelope(self) -> np.ndarray:
        """Hull vertices of the members' placed envelope points."""
        points = np.vstack([p.apply(body.envelope) for body, p in self.members])
        return points[ConvexHull(points).vertices]


def cluster_body(
    shape: Shape, members: tuple[tuple[SphereBody, Placement], ...]
) -> ClusterSphereBody:
    """The sphere composite of cluster ``shape`` from its members' bodies and placements."""
    centres = np.vstack([p.apply(body.centres) for body, p in members])
    radii = np.concatenate([p.scale * body.radii for body, p in members])
    # Grouped afresh into about 2√K groups: two clusters then meet in O(K) group pairs,
    # where the members' own groups would give O(K²).
    order, starts = group_spheres(centres, radii, large_alone=False)
    return ClusterSphereBody(
        shape=shape,
        centres=centres[order],
        radii=radii[order],
        group_starts=starts,
        volume_fraction=float(4.0 / 3.0 * np.pi * (radii**3).sum() / shape.volume),
        n_packed=int(sum(body.n_packed for body, _ in members)),
        envelope_points_per_sphere=members[0][0].envelope_points_per_sphere,
        members=members,
    )


def sphere_centre_of_mass(centres: np.ndarray, radii: np.ndarray) -> np.ndarray:
    """Volume-weighted mean of sphere centres (SCARLET-1.0's ``findCenterOfMass2``).

    Parameters
    ----------
    centres, radii
        (K, 3) centres and (K,) radii.

    Returns
    -------
    numpy.ndarray
        (3,) Σ r³·c / Σ r³: the centre of mass of the spheres as if they did not overlap.
    """
    weights = np.asarray(radii, dtype=float) ** 3
    return weights @ np.asarray(centres, dtype=float) / weights.sum()


def placed_spheres(body: SphereBody, placement: Placement) -> tuple[np.ndarray, np.ndarray]:
    """World centres (K, 3) and radii (K,) of ``body``'s spheres at ``placement``."""
    return placement.apply(body.centres), placement.scale * body.radii


def moving_spheres(
    body: SphereBody, scale: float, rotation: np.ndarray, start: np.ndarray, direction: np.ndarray
) -> MovingSpheres:
    """``body``'s spheres scaled, rotated and moved to ``start``, moving along ``direction``."""
    rotation = np.asarray(rotation, dtype=float).reshape(3, 3)
    start = np.asarray(start, dtype=float).reshape(3)
    direction = np.asarray(direction, dtype=float).reshape(3)
    centres = transform_points(body.centres, scale, rotation, start)
    unit = direction / np.sqrt(dot_rows(direction, direction))
    bounds = body.bounds.moved(scale, rotation, start)
    return MovingSpheres(centres, scale * body.radii, body.group_starts, unit, bounds)
