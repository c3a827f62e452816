"""The sphere-composite collision backend (``placement.backend = "spheres"``).

This module declares the backend and its ``[spheres]`` options, and imports the
packing, the contact search (:mod:`scarlet_spheres.scene`) and the export only when they
run: every config reads the options, and must not pay for the geometry with them.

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

from scarlet.backend.interface import Backend
from scarlet.config.options import Option, OptionTable
from scarlet.errors import ConfigError
from scarlet.files import atomic
from scarlet.files.cache import ArrayCache
from scarlet_spheres.rule_choices import (
    FIRST_SPHERES,
    OUTWARD_STEPS,
    OVERLAP_TESTS,
    STEPPING_STARTS,
)

if TYPE_CHECKING:
    from scarlet.placements import Aggregate, Placement, ShapeSpec
    from scarlet.printing.target import PrintTarget
    from scarlet.shapes.shape import Shape
    from scarlet_spheres.body import SphereBody
    from scarlet_spheres.scene import SphereScene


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
                   "sphere at the centre of mass, one at a random interior point (the "
                   "original's coarse-ash filling), or SCARLET-1.0's one at the mean of a "
                   "random third of the mesh's face corners, radius to the nearest (its "
                   "one-sphere fillings)", choices=FIRST_SPHERES),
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
            Option("overlap_test", str, "penetration", "which sphere pairs the stepping "
                   "search counts as overlapping: any that penetrate (a sphere inside "
                   "another included), or only those whose surfaces cross (SCARLET-1.0's "
                   "countIntersections2020; stepping only)", choices=OVERLAP_TESTS),
            Option("reference", str, "mesh", "each body's point that particle-cluster "
                   "growth aims along the rays and measures from (the cone's apex at the "
                   "core's): the mesh's centre of mass, or the volume-weighted centre of its "
                   "spheres (SCARLET-1.0's findCenterOfMass2)", choices=("mesh", "spheres")),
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
        """fine_step ≤ step; the surfaces-cross overlap test only with the stepping search."""
        step, fine = options["step"], options["fine_step"]
        if not fine <= step:
            raise ConfigError(f"[spheres] fine_step = {fine}: must be in (0, step = {step}]")
        if options["overlap_test"] != "penetration" and options["contact"] != "stepping":
            raise ConfigError(
                f'[spheres] overlap_test = "{options["overlap_test"]}": only the stepping '
                'search has it (set contact = "stepping")'
            )

    @cached_property
    def _cache(self) -> ArrayCache:
        return ArrayCache("spheres", root=self.cache_root)

    def prepare(self, shape: Shape) -> SphereBody:
        """Pack ``shape`` with spheres.

        Loads the cached packing if there is one, or takes the study's stored filling
        with ``filling = "stored"``. A cluster's body is its members' spheres as placed
        (:func:`scarlet_spheres.body.cluster_body`).
        """
        from scarlet.shapes.stored import stored_filling
        from scarlet_spheres.body import SphereBody, sphere_centre_of_mass
        from scarlet_spheres.clusters import group_spheres
        from scarlet_spheres.packing import sphere_packing

        if shape.spec.is_cluster:
            from scarlet.backend.clusters import member_bodies
            from scarlet_spheres.body import cluster_body

            return cluster_body(shape, member_bodies(self, shape))  # type: ignore[arg-type]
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
        reference = np.zeros(3)
        if self.options["reference"] == "spheres":
            reference = sphere_centre_of_mass(centres, radii)
        return SphereBody(
            shape=shape,
            centres=centres[order],
            radii=radii[order],
            group_starts=group_starts,
            volume_fraction=volume_fraction,
            n_packed=n_packed,
            envelope_points_per_sphere=self.options["envelope_points_per_sphere"],
            reference=reference,
        )

    def new_scene(self) -> SphereScene:
        """Return an empty scene using the configured contact mode."""
        from scarlet_spheres.scene import SphereScene

        return SphereScene(
            self.options["contact"],
            self.options["step"],
            self.options["fine_step"],
            self.options["stepping_start"],
            self.options["outward_steps"],
            self.options["overlap_test"],
        )

    def envelope_points(self, body: SphereBody, placement: Placement) -> np.ndarray:
        """World points on the body's spheres whose hull is its "spheres" envelope."""
        return placement.apply(body.envelope)

    def reference_point(self, body: SphereBody) -> np.ndarray:  # type: ignore[override]
        """The body's reference point (``[spheres] reference``), shape frame."""
        return body.reference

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
        from scarlet.shapes.placed_meshes import write_placed_meshes
        from scarlet_spheres.body import placed_spheres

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
