"""Porosity envelopes: the convex hull that V_ext is measured in (SPEC §5).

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

from scarlet.aggregate import Placement, ShapeSpec
from scarlet.backend import Backend, Body
from scarlet.errors import ConfigError
from scarlet.shapes import Shape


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
        from scarlet.registry import get_backend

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
    """Volume of the convex hull of a growing point set, updated incrementally.

    Only the current hull vertices and facet planes are kept. A new body's points are
    first tested against the facet planes (vectorised): a body whose bounding ball lies
    inside every facet plane, or whose points all lie inside the hull, leaves the hull
    unchanged and costs no hull computation; otherwise the hull is recomputed from its
    current vertices and the body's points outside it only. Points inside a convex hull
    never change it, so the volume is the hull of every point seen, exactly (to qhull's
    round-off).
    """

    def __init__(self) -> None:
        self.points = np.empty((0, 3))
        self.volume = 0.0
        self._planes = np.empty((0, 4))

    def outside(self, points: np.ndarray) -> np.ndarray:
        """The subset of ``points`` strictly outside the current hull (all of them while
        the hull has no volume yet)."""
        points = np.asarray(points, dtype=float)
        if not len(self._planes) or not len(points):
            return points
        centre = 0.5 * (points.min(axis=0) + points.max(axis=0))
        radius = float(np.sqrt(((points - centre) ** 2).sum(axis=1).max()))
        # Only a facet plane the bounding ball reaches can have a point outside it.
        near = self._planes[self._planes[:, :3] @ centre + self._planes[:, 3] > -radius]
        if not len(near):
            return points[:0]
        heights = points @ near[:, :3].T + near[:, 3]
        return points[(heights > 0.0).any(axis=1)]

    def add(self, points: np.ndarray) -> float:
        """Add points; return the new hull volume."""
        new = self.outside(points)
        if not len(new):
            return self.volume
        combined = np.vstack([self.points, new])
        try:
            hull = ConvexHull(combined)
        except (QhullError, ValueError):
            # Fewer than 4 points or all coplanar: no volume yet.
            self.points = combined
            self.volume = 0.0
            return self.volume
        self.points = combined[hull.vertices]
        self._planes = np.ascontiguousarray(hull.equations)
        self.volume = float(hull.volume)
        return self.volume
