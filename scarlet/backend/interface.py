"""The collision-backend interface that the placement driver calls.

A backend turns each shape into a *body* (its own per-shape representation: a sphere
packing, a set of convex parts, ...) and keeps a :class:`Scene`, the collision state
of the growing aggregate. The driver only ever asks a scene three things: add a placed
body, find where a body first touches the aggregate when it translates along a ray (for
all the candidates of one cone at once, a :class:`ContactQuery`:
:meth:`Scene.first_contacts`, which by default asks :meth:`Scene.first_contact` for
each), and (for checks) which bodies a placement would overlap. Porosity needs the
backend's envelope points; exports write the backend's files.

Backends register themselves under the entry-point group ``scarlet.backends`` (see
:mod:`scarlet.backend.registry`); the engine knows nothing else about them.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable, Mapping
from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any, ClassVar, Protocol

import numpy as np

from scarlet.config.options import OptionTable, options_from_defaults

if TYPE_CHECKING:
    from scarlet.placements import Aggregate, Placement, ShapeSpec
    from scarlet.printing.target import PrintTarget
    from scarlet.shapes.shape import Shape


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


#: The engine's candidate bound for :meth:`Scene.first_contacts`: given the first-contact
#: travels known exactly so far (one per candidate, NaN where not known), the travel per
#: candidate below which it cannot win.
CandidateBound = Callable[[np.ndarray], np.ndarray]


@dataclass(frozen=True)
class Contacts:
    """First contacts of a batch of candidates (see :meth:`Scene.first_contacts`).

    Attributes
    ----------
    travel
        (M,) travel of each candidate until first touch; ``inf`` for a miss. For a
        candidate that cannot win, any travel below its bound.
    partners
        Per candidate, the scene indices of the bodies it touches (as in
        :class:`Contact`); ``None`` for a miss or a candidate that cannot win.
    """

    travel: np.ndarray
    partners: tuple[tuple[int, ...] | None, ...]


@dataclass(frozen=True)
class CliFlag:
    """A command-line flag that a backend contributes (it sets one of its options).

    Attributes
    ----------
    flag
        The flag, e.g. ``"--bond"``.
    option
        The backend option it sets (its type, bounds and doc come from the declaration).
    commands
        The commands that take it (``"build"``, ``"export"``).
    """

    flag: str
    option: str
    commands: tuple[str, ...] = ("build", "export")


@dataclass(frozen=True, eq=False)
class ContactQuery:
    """The question of a contact search: where a body's candidates start and go.

    Candidate i translates ``body`` (at ``scale``, rotated by ``rotations[i]``) from
    ``starts[i]`` along ``directions[i]`` until it first touches the aggregate.
    :meth:`Scene.first_contacts` answers all M candidates of one cone at once;
    :meth:`Scene.first_contact` answers a query of one candidate (:meth:`one`,
    :meth:`candidate`), whose :attr:`rotation`, :attr:`start` and :attr:`direction` are
    the single rows.

    Attributes
    ----------
    body
        The moving body (from :meth:`Backend.prepare`), shared by every candidate.
    scale
        Its scale factor.
    rotations
        (M, 3, 3) rotation of each candidate.
    starts
        (M, 3) initial position of its centre of mass; the body must not overlap the
        scene there (the driver starts outside the aggregate's bounding sphere).
    directions
        (M, 3) vector of motion (unit length from the engine).
    max_travel
        Give up after this distance.
    tolerance
        Absolute contact tolerance: the final gap is in ``[0, tolerance]``.
    """

    body: Body
    scale: float
    rotations: np.ndarray
    starts: np.ndarray
    directions: np.ndarray
    max_travel: float
    tolerance: float

    @classmethod
    def one(
        cls,
        body: Body,
        scale: float,
        rotation: np.ndarray,
        start: np.ndarray,
        direction: np.ndarray,
        max_travel: float,
        tolerance: float,
    ) -> ContactQuery:
        """A query of one candidate: ``rotation`` (3, 3), ``start`` and ``direction`` (3,)."""
        return cls(
            body,
            scale,
            np.asarray(rotation, dtype=float).reshape(1, 3, 3),
            np.asarray(start, dtype=float).reshape(1, 3),
            np.asarray(direction, dtype=float).reshape(1, 3),
            max_travel,
            tolerance,
        )

    def __len__(self) -> int:
        """Number of candidates M."""
        return len(self.starts)

    def candidate(self, index: int) -> ContactQuery:
        """The query of candidate ``index`` alone."""
        rows = slice(index, index + 1)
        return replace(
            self,
            rotations=self.rotations[rows],
            starts=self.starts[rows],
            directions=self.directions[rows],
        )

    def _single(self, rows: np.ndarray) -> np.ndarray:
        if len(rows) != 1:
            raise ValueError(f"a query of {len(rows)} candidates has no single row")
        return rows[0]

    @property
    def rotation(self) -> np.ndarray:
        """The 3×3 rotation of a one-candidate query."""
        return self._single(self.rotations)

    @property
    def start(self) -> np.ndarray:
        """The start (3,) of a one-candidate query."""
        return self._single(self.starts)

    @property
    def direction(self) -> np.ndarray:
        """The direction (3,) of a one-candidate query."""
        return self._single(self.directions)


class Scene(ABC):
    """Collision state of one growing aggregate (bodies in world position)."""

    @abstractmethod
    def add(self, body: Body, placement: Placement) -> int:
        """Fix ``body`` at ``placement``; return its scene index (0, 1, 2, ... in order)."""

    @abstractmethod
    def first_contact(self, query: ContactQuery, min_travel: float = 0.0) -> Contact | None:
        """Translate a body from its start along its direction until it first touches.

        Parameters
        ----------
        query
            A one-candidate query (:meth:`ContactQuery.one`): the body, its scale,
            rotation, start and direction, the travel limit and the contact tolerance.
        min_travel
            The caller discards a contact before this travel (the candidate cannot
            win). As soon as the backend knows that the body stops before it, it may
            return any :class:`Contact` with a travel below ``min_travel`` (partners
            unused) instead of refining the contact; ignoring it is also correct. A miss
            is still reported as ``None``.

        Returns
        -------
        Contact or None
            ``None`` if the body travels ``query.max_travel`` without touching (a miss).
        """

    def first_contacts(self, query: ContactQuery, bound: CandidateBound | None = None) -> Contacts:
        """First contacts of the M candidates of ``query`` (all the candidates of one cone).

        Parameters
        ----------
        query
            The body, its scale, the candidates' rotations, starts and directions, the
            travel limit and the contact tolerance.
        bound
            The caller's candidate bound, or ``None``. The backend may call it at any
            time with the travels it knows exactly so far (NaN where not known; ``inf``
            for a miss) and report a candidate that stops before the bound returned for
            it as one that cannot win (without refining it). Ignoring it is correct.

        Returns
        -------
        Contacts
            The travel and partners of every candidate.

        Notes
        -----
        This default asks :meth:`first_contact` for each candidate in order, with the
        bound given the travels of the earlier candidates as ``min_travel``. Backends
        override it to evaluate the batch at once.
        """
        count = len(query)
        known = np.full(count, np.nan)
        travel = np.full(count, np.inf)
        partners: list[tuple[int, ...] | None] = [None] * count
        limits = np.zeros(count)
        changed = True
        for i in range(count):
            if bound is not None and changed:
                limits = np.broadcast_to(np.asarray(bound(known), dtype=float), (count,))
            changed = self._settle_candidate(query, i, float(limits[i]), travel, known, partners)
        return Contacts(travel, tuple(partners))

    def _settle_candidate(
        self,
        query: ContactQuery,
        index: int,
        limit: float,
        travel: np.ndarray,
        known: np.ndarray,
        partners: list[tuple[int, ...] | None],
    ) -> bool:
        """Search candidate ``index`` alone and record its answer: one step of a batch.

        :meth:`first_contact` with ``min_travel = limit``. A miss sets ``known[index]`` to
        ``inf``; a contact sets ``travel[index]``, and, when it is at ``limit`` or beyond
        (the candidate may win), ``known[index]`` and ``partners[index]`` too.

        Returns
        -------
        bool
            True when the candidate's exact travel became known (the caller's candidate
            bound may have changed).
        """
        contact = self.first_contact(query.candidate(index), min_travel=limit)
        if contact is None:
            known[index] = np.inf
            return False
        travel[index] = contact.travel
        if contact.travel < limit:
            return False
        known[index] = contact.travel
        partners[index] = contact.partners
        return True

    def overlapping(self, body: Body, placement: Placement, tolerance: float) -> tuple[int, ...]:
        """Scene indices of the bodies that ``body`` at ``placement`` penetrates.

        Penetrating means by more than ``tolerance``.

        Optional: only the validation suite's no-interpenetration check calls it (see
        :func:`supports_overlapping`). The default raises :class:`NotImplementedError`.
        """
        raise NotImplementedError(
            f"{type(self).__name__} does not implement Scene.overlapping(); the "
            "no-interpenetration check of the validation needs it"
        )

    @abstractmethod
    def __len__(self) -> int:
        """Number of bodies in the scene."""


def supports_overlapping(scene: Scene) -> bool:
    """True if ``scene``'s class implements the optional :meth:`Scene.overlapping`."""
    return type(scene).overlapping is not Scene.overlapping


class Backend(ABC):
    """A collision method: prepares shapes into bodies and makes scenes.

    A collision method. Subclasses set :attr:`name`, :attr:`defaults` and implement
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
    #: The declared options (the config table named after the backend). Subclasses
    #: declare an :class:`~scarlet.config.options.OptionTable` titled ``"[name]"`` with noun
    #: ``"option"``; :attr:`defaults` and :attr:`choices` are derived from it. (A
    #: 0.1.0-style subclass that sets only ``defaults`` and ``choices`` still works.)
    option_table: ClassVar[OptionTable] = OptionTable("[backend]", (), noun="option")
    #: Option names and their default values (derived from :attr:`option_table`).
    defaults: ClassVar[Mapping[str, Any]] = {}
    #: For string options: the allowed values (derived from :attr:`option_table`).
    choices: ClassVar[Mapping[str, tuple[str, ...]]] = {}
    #: True if this backend's :meth:`export` is the engine's print export
    #: (:func:`scarlet.printing.export_print`). It needs only the shapes, so ``scarlet
    #: export`` runs it without :meth:`prepare` (no preprocessing for a saved aggregate).
    exports_print: ClassVar[bool] = False

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        if "option_table" not in cls.__dict__ and "defaults" in cls.__dict__:
            cls.option_table = options_from_defaults(
                f"[{getattr(cls, 'name', cls.__name__)}]", cls.defaults, cls.choices
            )
        cls.defaults = cls.option_table.defaults()
        cls.choices = {o.name: o.choices for o in cls.option_table if o.choices}

    def __init__(
        self, options: Mapping[str, Any] | None = None, cache_root: str | Path | bool | None = None
    ) -> None:
        self.options: dict[str, Any] = self.validate_options(options or {})
        self.cache_root = cache_root

    @classmethod
    def validate_options(cls, options: Mapping[str, Any]) -> dict[str, Any]:
        """Check options against :attr:`option_table`; return the full set.

        Raises
        ------
        ConfigError
            For an unknown option, a value of the wrong type or out of its declared
            bounds or choices. Subclasses add checks between options in
            :meth:`check_options`.
        """
        resolved = cls.option_table.resolve(options)
        cls.check_options(resolved)
        return resolved

    @classmethod  # noqa: B027 (an optional hook: the default checks nothing more)
    def check_options(cls, options: dict[str, Any]) -> None:
        """Checks between resolved options; raise ConfigError on a bad combination."""

    @classmethod
    def cli_flags(cls) -> tuple[CliFlag, ...]:
        """Command-line flags of ``scarlet build`` and ``scarlet export`` for this backend.

        Each flag sets one of the backend's options (e.g. ``--bond`` sets
        ``exact.bond``); the CLI adds the flags of every installed backend. The default
        contributes none.
        """
        return ()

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

    def reference_point(self, body: Body) -> np.ndarray:
        """The body's reference point, in its shape frame at its loaded scale.

        The point that particle–cluster growth puts on the rays (the cone's apex at the
        core's, every candidate's on its ray) and measures the candidates' distances
        from. The default is the shape's centre of mass, the shape frame's origin.
        """
        return np.zeros(3)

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
        With :attr:`exports_print`, the default is the print export
        (:func:`scarlet.printing.export_print`: ``aggregate.stl`` and the print files of
        one printable solid; facts ``{"printable": report}``); without, it writes
        ``aggregate.stl``: every placed mesh, transformed, in one file (as the paper did),
        streamed, and no print file. Returns facts to merge into ``metrics.json``.
        """
        shapes = {s: b.shape for s, b in bodies.items()}
        if self.exports_print:
            from scarlet.printing.export import export_facts

            return export_facts(aggregate, shapes, out_dir, target)
        from scarlet.shapes.placed_meshes import write_placed_meshes

        return write_placed_meshes(aggregate, shapes, out_dir / "aggregate.stl")
