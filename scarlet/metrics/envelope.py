"""Porosity envelopes: the convex hull that V_ext is measured in (specification §5).

Two envelopes exist for every aggregate, whichever backend built it:

* ``"mesh"`` — the convex hull of the placed meshes (each shape's hull vertices,
  transformed): the exact envelope.
* a backend's own envelope, named after it — e.g. ``"spheres"``, the paper's hull of
  points on the outer sphere surfaces of the sphere-composite representation.
"""

from __future__ import annotations

import functools
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
from scipy.spatial import ConvexHull, QhullError

from scarlet.backend.interface import Backend, Body
from scarlet.errors import ConfigError
from scarlet.placements import Placement, ShapeSpec
from scarlet.runtime.jit import AVAILABLE, compiled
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


#: Point–plane heights a hull tracker computes with numpy before it uses the compiled
#: kernel (which gives the same masks): about what the kernel's one-time load in a
#: process (~0.25 s) saves, so that small builds do not pay for it.
NUMPY_HEIGHTS = 30_000_000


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
        #: Whether the triangles form a closed, consistently oriented surface.
        self._closed = False
        self._heights_done = 0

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
        # The compiled kernel once numpy has spent about its one-time load on the heights.
        self._heights_done += len(points) * len(near)
        jit = None if self._heights_done > NUMPY_HEIGHTS else False
        outside, seen[near] = beyond_masks(points, self._planes[near], self._tolerance, jit)
        return points[outside], seen

    @property
    def _tolerance(self) -> float:
        """Heights below this count as on a facet plane (round-off of the coordinates)."""
        return 1e-11 * self._scale

    def outside(self, points: np.ndarray) -> np.ndarray:
        """The subset of ``points`` outside the current hull.

        All of them while the hull has no volume yet.
        """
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
        if self._closed:
            # Only the facets around the rim can break the closure of a closed surface.
            on_rim = np.zeros(len(vertices), dtype=bool)
            on_rim[rim] = True
            around = kept & on_rim[self._triangles].any(axis=1)
            beyond = _patch_far_vertices(
                self._triangles[seen], self._triangles[around], patch, len(vertices)
            )
        else:
            opposite = _opposite_vertices(surface)
            beyond = None if opposite is None else opposite[-len(patch) :]
        if beyond is None:
            return False
        # Closed and convex at every edge of the new patch: the surface bounds a convex
        # body whose vertices are the old hull's survivors and the new points, which is
        # the hull of both.
        height = np.einsum("ijk,ik->ij", vertices[beyond], patch_planes[:, :3])
        if np.any(height + patch_planes[:, 3:] > self._tolerance):
            return False
        self._vertices = vertices
        self._scale = max(self._scale, float(np.abs(new).max()))
        self._triangles = surface
        self._closed = True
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
        self._closed = _opposite_vertices(self._triangles) is not None
        self._planes = planes
        self.volume = float(hull.volume)
        return self.volume


def _heights(points: np.ndarray, planes: np.ndarray) -> np.ndarray:
    """Signed heights of points above planes.

    Signed heights (P, F) of ``points`` (P, 3) above ``planes`` (F, 4: unit normal,
    offset).

    Element-wise products rather than a matrix product: for three coordinates, BLAS
    costs more than it saves (several times the CPU time, and its threads contend on a
    loaded machine), and the result does not depend on the BLAS build or thread count.
    """
    x, y, z = (points[:, k : k + 1] for k in range(3))
    return x * planes[:, 0] + y * planes[:, 1] + z * planes[:, 2] + planes[:, 3]


def beyond_masks(
    points: np.ndarray, planes: np.ndarray, tolerance: float, jit: bool | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Which ``points`` lie beyond some plane, and which ``planes`` some point lies beyond.

    Parameters
    ----------
    points
        (P, 3) points.
    planes
        (F, 4) planes (unit normal, offset).
    tolerance
        A point is beyond a plane when its height above it exceeds this.
    jit
        Use the compiled kernel: ``None`` when numba is installed, ``False`` for the
        pure-numpy reference (:func:`_heights` of every pair), which it equals exactly.

    Returns
    -------
    tuple of numpy.ndarray
        (P,) and (F,) boolean masks.
    """
    if jit is None:
        jit = AVAILABLE
    if jit:
        return _beyond_kernel()(
            np.ascontiguousarray(points, dtype=float),
            np.ascontiguousarray(planes, dtype=float),
            float(tolerance),
        )
    beyond = _heights(points, planes) > tolerance
    return beyond.any(axis=1), beyond.any(axis=0)


def _beyond_masks(
    points: np.ndarray, planes: np.ndarray, tolerance: float
) -> tuple[np.ndarray, np.ndarray]:  # pragma: no cover - compiled
    """Reference loops of :func:`beyond_masks`.

    :func:`beyond_masks` as loops: the heights of :func:`_heights`, operation for
    operation. A plane is seen as soon as one point is beyond it; a point is outside as
    soon as it is beyond one seen plane (every plane it is beyond is seen).
    """
    n_points, n_planes = points.shape[0], planes.shape[0]
    outside = np.zeros(n_points, dtype=np.bool_)
    seen = np.zeros(n_planes, dtype=np.bool_)
    for f in range(n_planes):
        a, b, c, d = planes[f, 0], planes[f, 1], planes[f, 2], planes[f, 3]
        for p in range(n_points):
            if points[p, 0] * a + points[p, 1] * b + points[p, 2] * c + d > tolerance:
                seen[f] = True
                break
    visible = np.flatnonzero(seen)
    for p in range(n_points):
        x, y, z = points[p, 0], points[p, 1], points[p, 2]
        for f in visible:
            if x * planes[f, 0] + y * planes[f, 1] + z * planes[f, 2] + planes[f, 3] > tolerance:
                outside[p] = True
                break
    return outside, seen


@functools.cache
def _beyond_kernel() -> Any:
    """:func:`_beyond_masks` compiled, on first use (numba is loaded then, not before)."""
    return compiled(_beyond_masks)


def _outward(points: np.ndarray, hull: ConvexHull) -> tuple[np.ndarray, np.ndarray]:
    """Hull triangles ordered so that their normals point outward, and their planes."""
    triangles = hull.simplices.copy()
    a, b, c = (points[triangles[:, k]] for k in range(3))
    flip = np.einsum("ij,ij->i", np.cross(b - a, c - a), hull.equations[:, :3]) < 0
    triangles[flip] = triangles[flip][:, [0, 2, 1]]
    return triangles, np.ascontiguousarray(hull.equations)


def _opposite_vertices(triangles: np.ndarray) -> np.ndarray | None:
    """The far vertex across each edge of each triangle of a closed surface.

    For each edge of each triangle (edges 01, 12, 20), the far vertex of the triangle
    across it, (T, 3); ``None`` unless the triangles form a closed, consistently oriented
    surface (every directed edge once, and its reverse once).
    """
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


def _edge_keys(triangles: np.ndarray, span: int, reverse: bool = False) -> np.ndarray:
    """One integer key per directed edge of each triangle.

    One integer per directed edge of each triangle (edges 01, 12, 20), (T·3,);
    ``reverse``: of the edges run backwards.
    """
    start, end = (
        (triangles[:, [1, 2, 0]], triangles) if reverse else (triangles, triangles[:, [1, 2, 0]])
    )
    return (start.astype(np.int64) * span + end).reshape(-1)


def _patch_far_vertices(
    removed: np.ndarray, around: np.ndarray, patch: np.ndarray, span: int
) -> np.ndarray | None:
    """The far vertices of a patched closed surface, from the triangles near the change.

    :func:`_opposite_vertices` of the patch's rows of a closed surface whose
    ``removed`` triangles are replaced by ``patch``, from the triangles near the change.

    ``around`` holds every kept triangle with a vertex on the removed ones. The new
    surface is closed and consistently oriented exactly when no directed edge of
    ``around`` and ``patch`` repeats, every patch edge runs backwards along one of them,
    and every edge of the hole (an edge of the removed triangles whose reverse was not
    removed) is a patch edge: a patch edge or a repeat elsewhere would need a vertex of
    the removed triangles, and the other kept edges were paired already. A patch edge
    running back along a kept edge closes the hole there (the kept edge's old partner
    was removed, or the patch edge would repeat one of ``around``). ``None`` if it
    is not closed; ``span`` exceeds every vertex index.
    """
    local = np.vstack([around, patch])
    keys = _edge_keys(local, span)
    order = np.argsort(keys)
    ordered = keys[order]
    if np.any(ordered[1:] == ordered[:-1]):
        return None
    backward = _edge_keys(patch, span, reverse=True)
    slot = np.minimum(np.searchsorted(ordered, backward), len(ordered) - 1)
    if not np.array_equal(ordered[slot], backward):
        return None
    # Each patch edge running back along a kept one closes an edge of the hole (a repeat
    # is excluded above): all of them are closed when they are as many.
    inner = np.sort(_edge_keys(removed, span))
    back = _edge_keys(removed, span, reverse=True)
    matched = inner[np.minimum(np.searchsorted(inner, back), len(inner) - 1)] == back
    if np.count_nonzero(order[slot] < 3 * len(around)) != len(back) - np.count_nonzero(matched):
        return None
    far = local[:, [2, 0, 1]].reshape(-1)
    return far[order[slot]].reshape(-1, 3)


def _volume(vertices: np.ndarray, triangles: np.ndarray) -> float:
    """Volume enclosed by closed, outward-oriented triangles.

    By the divergence theorem, about the vertices' centroid to keep round-off small.
    """
    centre = vertices[triangles[:, 0]].mean(axis=0)
    a, b, c = (vertices[triangles[:, k]] - centre for k in range(3))
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)
