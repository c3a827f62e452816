"""Porosity envelopes: the convex hull that V_ext is measured in (specification §5).

Two envelopes exist for every aggregate, whichever backend built it:

* ``"mesh"`` — the convex hull of the placed meshes (each shape's hull vertices,
  transformed): the exact envelope.
* a backend's own envelope, named after it — e.g. ``"spheres"``, the paper's hull of
  points on the outer sphere surfaces of the sphere-composite representation.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
from scipy.spatial import ConvexHull, QhullError

from scarlet.backend.interface import Backend, Body
from scarlet.errors import ConfigError
from scarlet.placements import Placement, ShapeSpec
from scarlet.shapes.shape import Shape


class EnvelopePoints:
    """Gives the envelope points of a placed body for one named envelope.

    Parameters
    ----------
    name
        ``"mesh"`` or the name of an installed backend.
    backend
        A backend instance to reuse when it is the one named (its bodies are prepared
        already); otherwise one is created from ``backend_options``.
    backend_options
        Options per backend name (the config's backend tables).
    cache_root
        Preprocessing cache root for a backend created here.
    """

    def __init__(
        self,
        name: str,
        backend: Backend | None = None,
        backend_options: Mapping[str, Mapping[str, Any]] | None = None,
        cache_root: str | Path | bool | None = None,
    ) -> None:
        self.name = name
        self._backend: Backend | None = None
        self._bodies: dict[ShapeSpec, Body] = {}
        if name == "mesh":
            return
        if backend is not None and backend.name == name:
            self._backend = backend
            return
        from scarlet.backend.registry import get_backend

        cls = get_backend(name)
        if cls.envelope != name:
            raise ConfigError(
                f"envelope {name!r}: backend '{name}' has no envelope of its own "
                f"(it uses '{cls.envelope}')"
            )
        options = (backend_options or {}).get(name, {})
        self._backend = cls(options, cache_root=cache_root)

    def use_bodies(self, bodies: Mapping[ShapeSpec, Body]) -> None:
        """Reuse bodies already prepared by the same backend."""
        self._bodies.update(bodies)

    def __call__(self, shape: Shape, placement: Placement) -> np.ndarray:
        """World points whose hull is this envelope of ``shape`` at ``placement``."""
        if self._backend is None:
            return placement.apply(shape.hull_vertices)
        body = self._bodies.get(shape.spec)
        if body is None:
            body = self._bodies[shape.spec] = self._backend.prepare(shape)
        return self._backend.envelope_points(body, placement)


class HullTracker:
    """Volume of the convex hull of a growing point set, updated locally.

    The hull is kept as outward-oriented triangles with their facet planes. A new body's
    points are tested against the planes first (vectorised, only the planes its bounding
    ball reaches): points inside the hull never change it, so a body inside costs
    nothing. Otherwise only the facets the outside points see are replaced: the hull of
    those facets' vertices and the outside points gives the new facets (the ones through
    a new point that no hull vertex lies beyond), and the surface is checked to be closed
    (every edge shared by two facets, opposite ways) before it is kept; if it is not
    (a degenerate, coplanar configuration), the whole hull is recomputed. Either way the
    volume is that of the hull of every point seen, to round-off.
    """

    def __init__(self) -> None:
        self.volume = 0.0
        self._scale = 1.0
        self._vertices = np.empty((0, 3))
        self._triangles = np.empty((0, 3), dtype=np.intp)
        self._planes = np.empty((0, 4))

    @property
    def points(self) -> np.ndarray:
        """The current hull vertices (every point seen while there is no volume yet)."""
        if not len(self._triangles):
            return self._vertices
        return self._vertices[np.unique(self._triangles)]

    def _beyond(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Rows of ``points`` outside the hull, and the mask of facets they see."""
        seen = np.zeros(len(self._planes), dtype=bool)
        if not len(points):
            return points, seen
        centre = 0.5 * (points.min(axis=0) + points.max(axis=0))
        radius = float(np.sqrt(((points - centre) ** 2).sum(axis=1).max()))
        # Only a facet plane the bounding ball reaches can have a point beyond it.
        near = np.flatnonzero(_heights(centre[None, :], self._planes)[0] > -radius)
        if not len(near):
            return points[:0], seen
        beyond = _heights(points, self._planes[near]) > self._tolerance
        seen[near] = beyond.any(axis=0)
        return points[beyond.any(axis=1)], seen

    @property
    def _tolerance(self) -> float:
        """Heights below this count as on a facet plane (round-off of the coordinates)."""
        return 1e-11 * self._scale

    def outside(self, points: np.ndarray) -> np.ndarray:
        """The subset of ``points`` outside the current hull (all of them while the hull
        has no volume yet)."""
        points = np.asarray(points, dtype=float)
        if not len(self._triangles):
            return points
        return self._beyond(points)[0]

    def add(self, points: np.ndarray) -> float:
        """Add points; return the new hull volume."""
        points = np.asarray(points, dtype=float)
        if not len(self._triangles):
            return self._rebuild(np.vstack([self._vertices, points]))
        new, seen = self._beyond(points)
        if not len(new):
            return self.volume
        if not self._replace(new, seen):
            self._rebuild(np.vstack([self.points, new]))
        return self.volume

    def _replace(self, new: np.ndarray, seen: np.ndarray) -> bool:
        """Swap the facets that ``new`` sees for the new ones; False if that fails."""
        rim = np.unique(self._triangles[seen])
        local = np.vstack([self._vertices[rim], new])
        try:
            hull = ConvexHull(local)
        except (QhullError, ValueError):
            return False
        triangles, planes = _outward(local, hull)
        through_new = (triangles >= len(rim)).any(axis=1)
        index = np.concatenate([rim, len(self._vertices) + np.arange(len(new))])
        patch, patch_planes = index[triangles[through_new]], planes[through_new]
        kept = ~seen
        surface = np.vstack([self._triangles[kept], patch])
        vertices = np.vstack([self._vertices, new])
        opposite = _opposite_vertices(surface)
        if opposite is None:
            return False
        # Closed and convex at every edge of the new patch: the surface bounds a convex
        # body whose vertices are the old hull's survivors and the new points, which is
        # the hull of both.
        beyond = opposite[-len(patch) :]
        height = np.einsum("ijk,ik->ij", vertices[beyond], patch_planes[:, :3])
        if np.any(height + patch_planes[:, 3:] > self._tolerance):
            return False
        self._vertices = vertices
        self._scale = max(self._scale, float(np.abs(new).max()))
        self._triangles = surface
        self._planes = np.vstack([self._planes[kept], patch_planes])
        self.volume = _volume(self._vertices, surface)
        if len(self._vertices) > 3 * len(surface) + 1000:
            self._rebuild(self.points)  # drop vertices no facet uses any more
        return True

    def _rebuild(self, points: np.ndarray) -> float:
        try:
            hull = ConvexHull(points)
        except (QhullError, ValueError):
            # Fewer than 4 points or all coplanar: no volume yet.
            self._vertices, self.volume = points, 0.0
            return self.volume
        used = hull.vertices
        remap = np.zeros(len(points), dtype=np.intp)
        remap[used] = np.arange(len(used))
        triangles, planes = _outward(points, hull)
        self._vertices = points[used]
        self._scale = max(float(np.abs(self._vertices).max()), 1e-300)
        self._triangles = remap[triangles]
        self._planes = planes
        self.volume = float(hull.volume)
        return self.volume


def _heights(points: np.ndarray, planes: np.ndarray) -> np.ndarray:
    """Signed heights (P, F) of ``points`` (P, 3) above ``planes`` (F, 4: unit normal,
    offset).

    Element-wise products rather than a matrix product: for three coordinates, BLAS
    costs more than it saves (several times the CPU time, and its threads contend on a
    loaded machine), and the result does not depend on the BLAS build or thread count.
    """
    x, y, z = (points[:, k : k + 1] for k in range(3))
    return x * planes[:, 0] + y * planes[:, 1] + z * planes[:, 2] + planes[:, 3]


def _outward(points: np.ndarray, hull: ConvexHull) -> tuple[np.ndarray, np.ndarray]:
    """Hull triangles ordered so that their normals point outward, and their planes."""
    triangles = hull.simplices.copy()
    a, b, c = (points[triangles[:, k]] for k in range(3))
    flip = np.einsum("ij,ij->i", np.cross(b - a, c - a), hull.equations[:, :3]) < 0
    triangles[flip] = triangles[flip][:, [0, 2, 1]]
    return triangles, np.ascontiguousarray(hull.equations)


def _opposite_vertices(triangles: np.ndarray) -> np.ndarray | None:
    """For each edge of each triangle (edges 01, 12, 20), the far vertex of the triangle
    across it, (T, 3); ``None`` unless the triangles form a closed, consistently oriented
    surface (every directed edge once, and its reverse once)."""
    edges = triangles[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2).astype(np.int64)
    far = triangles[:, [2, 0, 1]].reshape(-1)
    span = int(edges.max()) + 1
    forward = edges[:, 0] * span + edges[:, 1]
    order = np.argsort(forward)
    ordered = forward[order]
    if np.any(ordered[1:] == ordered[:-1]):
        return None
    backward = edges[:, 1] * span + edges[:, 0]
    slot = np.minimum(np.searchsorted(ordered, backward), len(ordered) - 1)
    if not np.array_equal(ordered[slot], backward):
        return None
    return far[order[slot]].reshape(-1, 3)


def _volume(vertices: np.ndarray, triangles: np.ndarray) -> float:
    """Volume enclosed by closed, outward-oriented triangles (divergence theorem, about
    the vertices' centroid to keep round-off small)."""
    centre = vertices[triangles[:, 0]].mean(axis=0)
    a, b, c = (vertices[triangles[:, k]] - centre for k in range(3))
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)
