"""Exact closest points between the surfaces of placed triangle meshes.

Used to put a bonding neck where two particles of an aggregate touch. Each mesh gets
one FCL bounding-volume tree per scale it is placed at, built in its own frame (scaled)
and shared by every placement at that scale: a placement is then a rigid transform, and
one ``fcl.distance`` between two placed trees gives the exact surface gap and a closest
point on each surface (world coordinates). FCL cannot scale a tree, so each distinct
(mesh, scale) pair is one build; the trees are kept in a :class:`TreeCache` of bounded
size (an aggregate whose sizes come from a table has a handful of scales per shape; one
of continuous sizes rebuilds a tree per particle, still linear in the triangles).
"""

from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass
from functools import cached_property

import fcl
import numpy as np

from scarlet.shapes.fcl_geometry import mesh_geometry

_NEAREST = fcl.DistanceRequest(enable_nearest_points=True)
#: Triangles of trees a :class:`TreeCache` keeps by default (an FCL tree takes about
#: 560 bytes per triangle: some 110 MB).
CACHE_TRIANGLES = 200_000


@dataclass(eq=False)
class Surface:
    """A triangle mesh in its own frame.

    Attributes
    ----------
    vertices
        (N, 3) coordinates.
    faces
        (M, 3) vertex indices.
    """

    vertices: np.ndarray
    faces: np.ndarray

    @cached_property
    def centre(self) -> np.ndarray:
        """Centre of the bounding box."""
        return 0.5 * (self.vertices.min(axis=0) + self.vertices.max(axis=0))

    @cached_property
    def radius(self) -> float:
        """Radius of the bounding sphere about :attr:`centre`."""
        return float(np.linalg.norm(self.vertices - self.centre, axis=1).max())


@dataclass(eq=False)
class PlacedSurface:
    """A :class:`Surface` moved to world position: ``rotation @ (scale * p) + translation``."""

    surface: Surface
    scale: float
    rotation: np.ndarray
    translation: np.ndarray

    @cached_property
    def centre(self) -> np.ndarray:
        """World centre of the bounding sphere."""
        return self.scale * np.asarray(self.rotation, float) @ self.surface.centre + np.asarray(
            self.translation, float
        )

    @property
    def radius(self) -> float:
        """World radius of the bounding sphere."""
        return self.scale * self.surface.radius


class TreeCache:
    """FCL trees of scaled meshes, built on first use, with a triangle budget.

    FCL trees of scaled meshes, built on first use, the least recently used dropped
    once more than ``capacity`` triangles are held.
    """

    def __init__(self, capacity: int = CACHE_TRIANGLES) -> None:
        self.capacity = capacity
        self.builds = 0
        self._trees: OrderedDict[tuple[Surface, float], tuple[fcl.BVHModel, int]] = OrderedDict()
        self._held = 0

    def tree(self, surface: Surface, scale: float, source: str) -> fcl.BVHModel:
        """The tree of ``surface`` scaled by ``scale`` (in its own frame)."""
        key = (surface, float(scale))  # by identity (eq=False), kept alive with its tree
        if key in self._trees:
            self._trees.move_to_end(key)
            return self._trees[key][0]
        model = mesh_geometry(scale * surface.vertices, surface.faces, source)
        self.builds += 1
        self._trees[key] = (model, len(surface.faces))
        self._held += len(surface.faces)
        while self._held > self.capacity and len(self._trees) > 1:
            _, (_, size) = self._trees.popitem(last=False)
            self._held -= size
        return model


def _triangle(placed: PlacedSurface, index: int) -> np.ndarray:
    """World corners (3, 3) of triangle ``index`` of a placed surface."""
    corners = placed.surface.vertices[placed.surface.faces[index]]
    return (placed.scale * corners) @ np.asarray(placed.rotation, float).T + placed.translation


def _edges(triangle: np.ndarray) -> np.ndarray:
    """The three edges (3, 2, 3) of a triangle (3, 3)."""
    return np.stack([triangle, np.roll(triangle, -1, axis=0)], axis=1)


def _edge_hits(edges: np.ndarray, triangle: np.ndarray) -> np.ndarray:
    """Points where segments ``edges`` (K, 2, 3) cross ``triangle`` (3, 3) (Möller–Trumbore)."""
    start, direction = edges[:, 0], edges[:, 1] - edges[:, 0]
    side_1, side_2 = triangle[1] - triangle[0], triangle[2] - triangle[0]
    normal = np.cross(direction, side_2)
    det = normal @ side_1
    ok = np.abs(det) > 1e-300
    inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
    offset = start - triangle[0]
    u = np.einsum("ij,ij->i", offset, normal) * inv
    cross = np.cross(offset, side_1)
    v = np.einsum("ij,ij->i", cross, direction) * inv
    t = (cross @ side_2) * inv
    hit = ok & (u >= 0) & (v >= 0) & (u + v <= 1) & (t >= 0) & (t <= 1)
    return start[hit] + t[hit, None] * direction[hit]


def crossing_point(first: np.ndarray, second: np.ndarray) -> np.ndarray | None:
    """Midpoint of the segment where two crossing triangles meet.

    Midpoint of the segment where two crossing triangles (3, 3) meet, or ``None`` when
    no edge of either crosses the other (they do not cross, or are coplanar).
    """
    hits = np.vstack([_edge_hits(_edges(first), second), _edge_hits(_edges(second), first)])
    if len(hits) == 0:
        return None
    return 0.5 * (hits.min(axis=0) + hits.max(axis=0))


def closest_points(
    a: PlacedSurface, b: PlacedSurface, trees: TreeCache, source: str = "surfaces"
) -> tuple[float, np.ndarray, np.ndarray]:
    """Exact gap and closest points between the surfaces of ``a`` and ``b``.

    Parameters
    ----------
    a, b
        The two placed meshes.
    trees
        Where their FCL trees are built and kept.
    source
        Name used in geometry error messages.

    Returns
    -------
    (gap, point_a, point_b)
        The surface distance and a point of each surface (world coordinates) that
        realises it. Where the surfaces cross the gap is 0 and both points are the same
        point of both surfaces (on the first crossing triangle pair FCL finds).
    """
    objects = [
        fcl.CollisionObject(
            trees.tree(placed.surface, placed.scale, source),
            fcl.Transform(
                np.asarray(placed.rotation, float), np.asarray(placed.translation, float)
            ),
        )
        for placed in (a, b)
    ]
    result = fcl.DistanceResult()
    gap = max(float(fcl.distance(objects[0], objects[1], _NEAREST, result)), 0.0)
    point_a, point_b = (np.asarray(point, dtype=float) for point in result.nearest_points)
    if gap == 0.0:
        crossing = crossing_point(_triangle(a, result.b1), _triangle(b, result.b2))
        if crossing is not None:
            point_a = point_b = crossing
    return gap, point_a, point_b
