"""A minimal third backend: every shape is one sphere.

:class:`MinimalBackend` (``"minimal"``) represents every shape by one sphere, its
bounding sphere about the centre of mass (or the sphere of equal volume): the smallest
backend that honours the whole contract of :mod:`scarlet.backend.interface`, written to be read
(see ``docs/backends.md``). It does not implement the optional
:meth:`~scarlet.backend.interface.Scene.overlapping`. :func:`backend_available` registers
a backend by name for the duration of a block (for tests of a backend without an entry
point).
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from scarlet.backend.interface import Backend, Contact, ContactQuery, Scene
from scarlet.config.options import Option, OptionTable
from scarlet.errors import BackendError
from scarlet.placements import Placement
from scarlet.shapes.shape import Shape


@dataclass(frozen=True)
class BallBody:
    """A shape represented by one sphere of ``radius`` (at scale 1) about its centre."""

    shape: Shape
    radius: float


class BallScene(Scene):
    """Fixed spheres; contact of a moving sphere is the first root of a quadratic."""

    def __init__(self) -> None:
        self.centres = np.empty((0, 3))
        self.radii = np.empty(0)

    def add(self, body: BallBody, placement: Placement) -> int:
        """Fix a sphere at the placement's translation; return its index."""
        self.centres = np.vstack([self.centres, placement.translation[None, :]])
        self.radii = np.append(self.radii, body.radius * placement.scale)
        return len(self.radii) - 1

    def first_contact(self, query: ContactQuery, min_travel: float = 0.0) -> Contact | None:
        """Where the moving sphere first meets a fixed one (all spheres at once)."""
        if not len(self.radii):
            return None
        direction, tolerance = query.direction, query.tolerance
        reach = self.radii + query.body.radius * query.scale
        offset = query.start[None, :] - self.centres
        # |offset + t·direction| = reach: t² + 2bt + c = 0 with a unit direction.
        b = offset @ direction
        c = np.einsum("ij,ij->i", offset, offset) - reach**2
        if np.any(c < -(tolerance**2)):
            raise BackendError("the moving body overlaps the aggregate at its start")
        disc = b**2 - c
        hit = disc >= 0
        travel = np.where(hit, -b - np.sqrt(np.where(hit, disc, 0.0)), np.inf)
        travel = np.where(travel >= 0, travel, np.inf)
        first = float(travel.min())
        if not first <= query.max_travel:
            return None
        stop = max(first - 0.5 * tolerance, 0.0)  # a gap in [0, tolerance]
        partners = np.flatnonzero(travel <= stop + tolerance)
        return Contact(stop, tuple(int(i) for i in partners))

    def __len__(self) -> int:
        return len(self.radii)


class MinimalBackend(Backend):
    """One sphere per shape: the smallest complete backend (a worked example)."""

    name: ClassVar[str] = "minimal"
    envelope: ClassVar[str] = "mesh"
    option_table: ClassVar[OptionTable] = OptionTable(
        "[minimal]",
        (
            Option(
                "radius",
                str,
                "bounding",
                "the sphere of a shape: its bounding sphere about the centre of mass, or "
                "the sphere of equal volume",
                choices=("bounding", "equivalent"),
            ),
        ),
        "One sphere per shape (scarlet.testing's example backend).",
        noun="option",
    )

    def prepare(self, shape: Shape) -> BallBody:
        """The shape's sphere (no cache: it is one number)."""
        if self.options["radius"] == "equivalent":
            radius = (3.0 * shape.volume / (4.0 * math.pi)) ** (1.0 / 3.0)
        else:
            radius = float(np.linalg.norm(shape.hull_vertices, axis=1).max())
        return BallBody(shape, radius)

    def new_scene(self) -> BallScene:
        """An empty scene."""
        return BallScene()

    def describe(self, body: BallBody) -> dict[str, Any]:
        """The sphere's radius (at scale 1)."""
        return {"radius": body.radius}


@contextmanager
def backend_available(cls: type[Backend]) -> Iterator[str]:
    """Make ``cls`` available by name while the block runs; yield its name."""
    from scarlet.backend.registry import available_backends, register_backend, unregister_backend

    if cls.name in available_backends():
        yield cls.name
        return
    register_backend(cls)
    try:
        yield cls.name
    finally:
        unregister_backend(cls.name)
