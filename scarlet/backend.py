"""The collision-backend interface that the placement driver calls.

A backend turns each shape into a *body* (its own per-shape representation: a sphere
packing, a set of convex parts, ...) and keeps a :class:`Scene`, the collision state
of the growing aggregate. The driver only ever asks a scene three things: add a placed
body, find where a body first touches the aggregate when it translates along a ray, and
(for checks) which bodies a placement would overlap. Porosity needs the backend's
envelope points; exports write the backend's files.

Backends register themselves under the entry-point group ``scarlet.backends`` (see
:mod:`scarlet.registry`); the engine knows nothing else about them.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, ClassVar, Protocol

import numpy as np

from scarlet.errors import ConfigError

if TYPE_CHECKING:
    from scarlet.aggregate import Aggregate, Placement, ShapeSpec
    from scarlet.print_target import PrintTarget
    from scarlet.shapes import Shape


class Body(Protocol):
    """A backend's per-shape representation, at the scale the shape was loaded at."""

    shape: Shape


@dataclass(frozen=True)
class Contact:
    """Where a translating body first touches the aggregate.

    Attributes
    ----------
    travel
        Distance moved along the (unit) direction from the start point until first
        touch. At ``start + travel * direction`` the body overlaps nothing and its gap to
        the aggregate is below the contact tolerance.
    partners
        Scene indices of the bodies it touches there (within the tolerance).
    """

    travel: float
    partners: tuple[int, ...]


class Scene(ABC):
    """Collision state of one growing aggregate (bodies in world position)."""

    @abstractmethod
    def add(self, body: Body, placement: Placement) -> int:
        """Fix ``body`` at ``placement``; return its scene index (0, 1, 2, ... in order)."""

    @abstractmethod
    def first_contact(
        self,
        body: Body,
        scale: float,
        rotation: np.ndarray,
        start: np.ndarray,
        direction: np.ndarray,
        max_travel: float,
        tolerance: float,
        min_travel: float = 0.0,
    ) -> Contact | None:
        """Translate a body from ``start`` along ``direction`` until it first touches.

        Parameters
        ----------
        body
            The moving body (from :meth:`Backend.prepare`).
        scale, rotation
            Its scale factor and 3×3 rotation.
        start
            Initial position of its centre of mass; the body must not overlap the scene
            there (the driver starts outside the aggregate's bounding sphere).
        direction
            Unit vector of motion.
        max_travel
            Give up after this distance.
        tolerance
            Absolute contact tolerance: the final gap is in ``[0, tolerance]``.
        min_travel
            The caller discards a contact before this travel (the candidate cannot
            win). As soon as the backend knows that the body stops before it, it may
            return any :class:`Contact` with a travel below ``min_travel`` (partners
            unused) instead of refining the contact; ignoring it is also correct. A miss
            is still reported as ``None``.

        Returns
        -------
        Contact or None
            ``None`` if the body travels ``max_travel`` without touching (a miss).
        """

    @abstractmethod
    def overlapping(self, body: Body, placement: Placement, tolerance: float) -> tuple[int, ...]:
        """Scene indices of bodies that ``body`` at ``placement`` penetrates by more than
        ``tolerance`` (used to check the no-interpenetration invariant)."""

    @abstractmethod
    def __len__(self) -> int:
        """Number of bodies in the scene."""


class Backend(ABC):
    """A collision method. Subclasses set :attr:`name`, :attr:`defaults` and implement
    :meth:`prepare` and :meth:`new_scene`.

    Parameters
    ----------
    options
        Backend options (the config table named after the backend, e.g. ``[spheres]``);
        unknown keys or bad values raise :class:`~scarlet.errors.ConfigError`.
    cache_root
        Root folder of the on-disk preprocessing cache; ``None`` for the default,
        ``False`` to disable caching.
    """

    #: Registry name (``placement.backend`` in the config).
    name: ClassVar[str]
    #: Name of the envelope this backend's porosity uses natively.
    envelope: ClassVar[str] = "mesh"
    #: Option names and their default values (types are checked against these).
    defaults: ClassVar[Mapping[str, Any]] = {}
    #: For string options: the allowed values.
    choices: ClassVar[Mapping[str, tuple[str, ...]]] = {}

    def __init__(
        self, options: Mapping[str, Any] | None = None, cache_root: str | Path | bool | None = None
    ) -> None:
        self.options: dict[str, Any] = self.validate_options(options or {})
        self.cache_root = cache_root

    @classmethod
    def validate_options(cls, options: Mapping[str, Any]) -> dict[str, Any]:
        """Check option names and types against :attr:`defaults`; return the full set.

        Raises
        ------
        ConfigError
            For an unknown option, a value of the wrong type, or a string outside
            :attr:`choices`. Subclasses add range checks in :meth:`check_options`.
        """
        resolved = dict(cls.defaults)
        for key, value in options.items():
            if key not in cls.defaults:
                known = ", ".join(sorted(cls.defaults)) or "none"
                raise ConfigError(
                    f"[{cls.name}] has no option '{key}' (options of this backend: {known})"
                )
            default = cls.defaults[key]
            if isinstance(default, bool):
                ok = isinstance(value, bool)
            elif isinstance(default, int):
                ok = isinstance(value, int) and not isinstance(value, bool)
            elif isinstance(default, float):
                ok = isinstance(value, int | float) and not isinstance(value, bool)
                value = float(value) if ok else value
            elif isinstance(default, str):
                ok = isinstance(value, str)
            else:
                ok = True
            if not ok:
                raise ConfigError(
                    f"[{cls.name}] {key} = {value!r}: expected a {type(default).__name__}"
                )
            if key in cls.choices and value not in cls.choices[key]:
                allowed = ", ".join(repr(c) for c in cls.choices[key])
                raise ConfigError(f"[{cls.name}] {key} = {value!r}: must be one of {allowed}")
            resolved[key] = value
        cls.check_options(resolved)
        return resolved

    @classmethod  # noqa: B027 (an optional hook: the default checks nothing more)
    def check_options(cls, options: dict[str, Any]) -> None:
        """Range checks on resolved options; raise ConfigError on a bad value."""

    @abstractmethod
    def prepare(self, shape: Shape) -> Body:
        """Turn a loaded shape into this backend's body (cached where expensive)."""

    @abstractmethod
    def new_scene(self) -> Scene:
        """Return an empty scene."""

    def envelope_points(self, body: Body, placement: Placement) -> np.ndarray:
        """World points whose convex hull is this backend's envelope of one body.

        The default is the mesh envelope: the shape's convex-hull vertices.
        """
        return placement.apply(body.shape.hull_vertices)

    def describe(self, body: Body) -> dict[str, Any]:
        """Per-shape facts for reports (e.g. packing fraction, number of parts)."""
        return {}

    def export(
        self,
        aggregate: Aggregate,
        bodies: Mapping[ShapeSpec, Body],
        out_dir: Path,
        target: PrintTarget | None = None,
    ) -> dict[str, Any]:
        """Write this backend's files for a finished aggregate into ``out_dir``.

        ``target`` is the ``[print]`` table (``None``: its defaults); a backend that
        writes a print file (``aggregate_print.stl``) follows it, others may ignore it.
        The default writes ``aggregate.stl``: every placed mesh, transformed, in one file
        (as the paper did), and no print file. Returns facts to merge into
        ``metrics.json``.
        """
        from scarlet.meshes import write_placed_meshes

        write_placed_meshes(
            aggregate, {s: b.shape for s, b in bodies.items()}, out_dir / "aggregate.stl"
        )
        return {}
