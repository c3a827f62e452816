"""The sphere-composite collision backend (``placement.backend = "spheres"``).

Every shape is filled with non-overlapping spheres once (:mod:`scarlet_spheres.packing`,
cached on disk) into a :class:`~scarlet_spheres.body.SphereBody`; contact between bodies
is then contact between sphere sets (:mod:`scarlet_spheres.contact`), found by exact
time of impact or by the paper's stepping search.
"""

from __future__ import annotations

import io
from collections.abc import Mapping
from functools import cached_property
from pathlib import Path
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from scarlet.backend.interface import (
    Backend,
    CandidateBound,
    Contact,
    ContactQuery,
    Contacts,
    Scene,
)
from scarlet.config.options import Option, OptionTable
from scarlet.errors import ConfigError
from scarlet.files import atomic
from scarlet.files.cache import ArrayCache
from scarlet.shapes.placed_meshes import write_placed_meshes
from scarlet.shapes.stored import stored_filling
from scarlet_spheres.batched import batched_contacts
from scarlet_spheres.body import SphereBody, moving_spheres, placed_spheres
from scarlet_spheres.clusters import MovingSpheres, group_spheres
from scarlet_spheres.contact import (
    OUTWARD_STEPS,
    STEPPING_STARTS,
    analytic_contact,
    stepping_contact,
)
from scarlet_spheres.packing import sphere_packing
from scarlet_spheres.sphere_set import SphereSet

if TYPE_CHECKING:
    from scarlet.placements import Aggregate, Placement, ShapeSpec
    from scarlet.printing.target import PrintTarget
    from scarlet.shapes.shape import Shape


class SphereScene(Scene):
    """Collision state of an aggregate of sphere composites.

    Parameters
    ----------
    contact
        ``"analytic"`` (exact time of impact) or ``"stepping"`` (the paper's search).
    step, fine_step
        δ and δ₂ of the stepping search, as fractions of the particle size.
    stepping_start, outward_steps
        Where the stepping search starts and how its outward steps go
        (:func:`scarlet_spheres.contact.stepping_contact`).
    """

    def __init__(
        self,
        contact: str = "analytic",
        step: float = 0.05,
        fine_step: float = 5e-4,
        stepping_start: str = "bounding_sphere",
        outward_steps: str = "constant",
    ):
        self.contact = contact
        self.step = step
        self.fine_step = fine_step
        self.stepping_start = stepping_start
        self.outward_steps = outward_steps
        self.spheres = SphereSet()

    def __len__(self) -> int:
        return len(self.spheres)

    def add(self, body: SphereBody, placement: Placement) -> int:
        """Fix ``body`` at ``placement``; return its scene index."""
        return self.spheres.add(*placed_spheres(body, placement), body.group_starts)

    def first_contact(self, query: ContactQuery, min_travel: float = 0.0) -> Contact | None:
        """Translate the query's body from its start along its direction until it first
        touches.

        In ``"analytic"`` mode the final gap is in [0, ``tolerance``] (in practice a few
        units of round-off). In ``"stepping"`` mode it is below the last outward step
        (at most a few ``fine_step`` × size), the paper's resolution, and partners are the
        bodies within the larger of that and ``tolerance``. ``min_travel``: see
        :meth:`scarlet.backend.interface.Scene.first_contact` (used by the analytic mode).
        """
        body = query.body
        moving = moving_spheres(body, query.scale, query.rotation, query.start, query.direction)
        if self.contact == "analytic":
            return analytic_contact(
                self.spheres, moving, query.max_travel, query.tolerance, min_travel
            )
        size = body.shape.feret * query.scale
        result = stepping_contact(
            self.spheres,
            moving,
            query.max_travel,
            query.tolerance,
            size,
            self.step,
            self.fine_step,
            start=self.stepping_start,
            outward=self.outward_steps,
            line_point=query.start,
        )
        return None if result is None else result.contact

    def first_contacts(self, query: ContactQuery, bound: CandidateBound | None = None) -> Contacts:
        """First contacts of a batch of candidates (see
        :meth:`scarlet.backend.interface.Scene.first_contacts`): in ``"analytic"`` mode all
        at once (:func:`scarlet_spheres.batched.batched_contacts`), the same contacts as
        :meth:`first_contact` gives one by one; in ``"stepping"`` mode, and for a single
        candidate (loose setups), one by one."""
        if self.contact != "analytic" or len(query) == 1:
            return super().first_contacts(query, bound)
        return batched_contacts(self.spheres, query, bound)

    def overlapping(
        self, body: SphereBody, placement: Placement, tolerance: float
    ) -> tuple[int, ...]:
        """Scene indices of the bodies that ``body`` at ``placement`` penetrates by more
        than ``tolerance`` (a sphere inside another counts)."""
        centres, radii = placed_spheres(body, placement)
        moving = MovingSpheres(centres, radii, body.group_starts, np.array([1.0, 0.0, 0.0]))
        _, j, _ = self.spheres.close_pairs(moving, 0.0, -tolerance)
        return tuple(int(i) for i in np.unique(self.spheres.owner[j]))


class SphereBackend(Backend):
    """The paper's sphere-composite method.

    Options: the ``[spheres]`` config table, declared in :attr:`option_table` (``scarlet
    backends`` lists them). The paper's runs used N_sp = 300 and passed
    ``N_iter_max_per_sphere = 10`` (its loop then evaluates 11 candidates); the outer
    layer criterion of ``outer_only`` is :func:`scarlet_spheres.packing.outer_layer`; the
    stepping search's n-th coarse step moves n·δ·size and its m-th fine step m·δ₂·size.
    """

    name: ClassVar[str] = "spheres"
    envelope: ClassVar[str] = "spheres"
    option_table: ClassVar[OptionTable] = OptionTable(
        "[spheres]",
        (
            Option("filling", str, "packed", "the shape's spheres: packed here (n_spheres, "
                   "...), or the study's stored filling of its own ash polyhedra (built-in "
                   'fine_ash / coarse_ash with mesh = "scarlet-1.0")',
                   choices=("packed", "stored")),
            Option("n_spheres", int, 300, "N_sp, spheres packed per shape (fewer if the solid "
                   "fills up first)", low=1, high=1_000_000, rule="must be an integer in "
                   "[1, 1000000]"),
            Option("n_candidates", int, 10, "random candidate points per sphere, largest kept",
                   low=1, high=10_000, rule="must be an integer in [1, 10000]"),
            Option("outer_only", bool, False, "keep only the outer layer of each packing "
                   "(the paper's O_ext)"),
            Option("radius_rule", str, "surface", "sphere radius: distance to the mesh surface "
                   "or to the nearest vertex (the paper's rule)", choices=("surface", "vertex")),
            Option("first_sphere", str, "centre", "where the packing starts: the largest "
                   "sphere at the centre of mass, or one at a random interior point (the "
                   "original's coarse-ash filling)", choices=("centre", "random")),
            Option("packing_variant", int, 0, "0: the packing seeded by the shape and options; "
                   "k ≥ 1: the k-th other random packing with the same options", low=0,
                   high=1_000_000, rule="must be an integer in [0, 1000000]"),
            Option("contact", str, "analytic", "exact time of impact, or the paper's stepping "
                   "search", choices=("analytic", "stepping")),
            Option("step", float, 0.05, "δ, coarse inward step of the stepping search",
                   unit="fraction of size", low=0.0, high=1.0, low_open=True,
                   rule="must be in (0, 1] (a fraction of the particle size)"),
            Option("fine_step", float, 0.0005, "δ₂, fine outward step of the stepping search "
                   "(at most step)", unit="fraction of size", low=0.0, high=1.0, low_open=True),
            Option("stepping_start", str, "bounding_sphere", "where the stepping search "
                   "starts: 1.1 sizes before the body's bounding sphere meets the aggregate, "
                   "or one size beyond where its centre line leaves the outermost sphere "
                   "(SCARLET-1.0 as coded)", choices=STEPPING_STARTS),
            Option("outward_steps", str, "constant", "outward steps of the stepping search: "
                   "δ₂·size each, or growing m·δ₂·size (SCARLET-1.0 as coded)",
                   choices=OUTWARD_STEPS),
            Option("envelope_points_per_sphere", int, 768, "points per sphere of the "
                   "'spheres' porosity envelope", low=8, high=100_000,
                   rule="must be an integer in [8, 100000]"),
            Option("stl_max_mb", float, 200.0, "largest size of aggregate.stl: each shape is "
                   "decimated once to its per-particle share", unit="MB", low=0.0,
                   low_open=True, rule="must be positive (megabytes)"),
            Option("stl_full_resolution", bool, False, "write every mesh of aggregate.stl at "
                   "full resolution, whatever the file size"),
        ),
        "The sphere-composite backend (SCARLET-1.0's method).",
        noun="option",
    )  # fmt: skip

    @classmethod
    def check_options(cls, options: dict[str, Any]) -> None:
        """fine_step ≤ step."""
        step, fine = options["step"], options["fine_step"]
        if not fine <= step:
            raise ConfigError(f"[spheres] fine_step = {fine}: must be in (0, step = {step}]")

    @cached_property
    def _cache(self) -> ArrayCache:
        return ArrayCache("spheres", root=self.cache_root)

    def prepare(self, shape: Shape) -> SphereBody:
        """Pack ``shape`` with spheres (or load the cached packing, or take the stored
        filling with ``filling = "stored"``)."""
        if self.options["filling"] == "stored":
            stored = stored_filling(shape.spec)
            if stored is None:
                raise ConfigError(
                    f'[spheres] filling = "stored": shape {shape.spec.label} has no stored '
                    "filling (only the built-in fine_ash and coarse_ash with mesh = "
                    '"scarlet-1.0" have one); use filling = "packed"'
                )
            centres, radii = stored
            volume_fraction = float((4.0 / 3.0 * np.pi * radii**3).sum() / shape.volume)
            n_packed = len(radii)
        else:
            packing = sphere_packing(
                shape,
                n_spheres=self.options["n_spheres"],
                n_candidates=self.options["n_candidates"],
                radius_rule=self.options["radius_rule"],
                outer_only=self.options["outer_only"],
                cache=self._cache,
                first_sphere=self.options["first_sphere"],
                variant=self.options["packing_variant"],
            )
            centres, radii = packing.centres, packing.radii
            volume_fraction, n_packed = packing.volume_fraction, packing.n_packed
        order, group_starts = group_spheres(centres, radii)
        return SphereBody(
            shape=shape,
            centres=centres[order],
            radii=radii[order],
            group_starts=group_starts,
            volume_fraction=volume_fraction,
            n_packed=n_packed,
            envelope_points_per_sphere=self.options["envelope_points_per_sphere"],
        )

    def new_scene(self) -> SphereScene:
        """Return an empty scene using the configured contact mode."""
        return SphereScene(
            self.options["contact"],
            self.options["step"],
            self.options["fine_step"],
            self.options["stepping_start"],
            self.options["outward_steps"],
        )

    def envelope_points(self, body: SphereBody, placement: Placement) -> np.ndarray:
        """World points on the body's spheres whose hull is its "spheres" envelope."""
        return placement.apply(body.envelope)

    def describe(self, body: SphereBody) -> dict[str, Any]:
        """Number of spheres used and their volume fraction of the mesh."""
        facts: dict[str, Any] = {
            "n_spheres": len(body.radii),
            "packing_fraction": body.volume_fraction,
        }
        if body.n_packed != len(body.radii):
            facts["n_spheres_packed"] = body.n_packed
        return facts

    def export(
        self,
        aggregate: Aggregate,
        bodies: Mapping[ShapeSpec, SphereBody],
        out_dir: Path,
        target: PrintTarget | None = None,
    ) -> dict[str, Any]:
        """Write ``aggregate.stl`` (the placed meshes) and ``spheres.csv``.

        ``aggregate.stl`` holds every placed mesh, each shape decimated once so that the
        file stays within ``stl_max_mb`` megabytes (full resolution where it fits, or
        always with ``stl_full_resolution = true``). No print file: the placed meshes
        only touch where their spheres did (``scarlet export DIR --backend exact`` makes
        one); ``target`` is not used.

        ``spheres.csv`` has the columns ``x,y,z,r,particle``: one row per sphere in
        world coordinates, ``particle`` = 0 for the core and i for the i-th coating
        particle.
        """
        budget = None if self.options["stl_full_resolution"] else self.options["stl_max_mb"] * 1e6
        shapes = {s: b.shape for s, b in bodies.items()}
        facts = write_placed_meshes(aggregate, shapes, Path(out_dir) / "aggregate.stl", budget)
        blocks = []
        for index, placement in enumerate(aggregate.placements):
            centres, radii = placed_spheres(bodies[placement.shape], placement)
            blocks.append(np.column_stack((centres, radii, np.full(len(radii), float(index)))))
        table = np.vstack(blocks)
        buffer = io.StringIO()
        buffer.write("x,y,z,r,particle\n")
        np.savetxt(buffer, table, fmt=["%.12g"] * 4 + ["%d"], delimiter=",")
        atomic.write_text(Path(out_dir) / "spheres.csv", buffer.getvalue())
        facts["n_spheres_total"] = len(table)
        return facts
