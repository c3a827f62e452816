"""The exact-geometry collision backend: convex parts, FCL contact, printable union.

Each shape becomes an :class:`~scarlet_exact.body.ExactBody`: its CoACD convex parts
(:mod:`scarlet_exact.decompose`), or with ``decomposition = "none"`` the triangle mesh
itself as an FCL BVH. Contact is found in an :class:`~scarlet_exact.scene.ExactScene`
(FCL distance queries, conservative advancement); the porosity envelope is the convex
hull of the placed meshes (the base class's mesh envelope); the aggregate STL is one
watertight solid (:mod:`scarlet_exact.printable`).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any, ClassVar

from scarlet.aggregate import Aggregate, ShapeSpec
from scarlet.backend import Backend
from scarlet.cache import ArrayCache
from scarlet.errors import ConfigError
from scarlet.print_target import PrintTarget
from scarlet.shapes import Shape
from scarlet_exact.body import ExactBody
from scarlet_exact.decompose import convex_parts
from scarlet_exact.printable import export_aggregate
from scarlet_exact.scene import ExactScene

__all__ = ["ExactBackend", "ExactBody", "ExactScene"]


class ExactBackend(Backend):
    """Exact geometry: CoACD convex parts (or the mesh), FCL contact, printable union.

    Options (``[exact]`` in the config)
    -----------------------------------
    decomposition
        ``"coacd"`` (convex parts; default) or ``"none"`` (the triangle mesh as an FCL
        BVH: exactly the mesh, slower; for validation).
    threshold
        CoACD concavity threshold in [0.01, 1] (default 0.05); smaller gives more parts
        that fit the mesh more closely.
    max_parts
        Cap on the number of convex parts per shape (-1: no cap).
    seed
        CoACD's random seed (same seed, same parts).
    bond
        Diameter of the neck printed at every contact, as a fraction of the smaller
        particle's maximum length (default 0.01; 0 leaves touching parts unjoined); never
        below the print target's minimum feature (``[print] min_feature_mm``).

    The mesh detail of the exported solid follows the print target (``[print]``): see
    :mod:`scarlet_exact.printable`.
    """

    name: ClassVar[str] = "exact"
    envelope: ClassVar[str] = "mesh"
    defaults: ClassVar[Mapping[str, Any]] = {
        "decomposition": "coacd",
        "threshold": 0.05,
        "max_parts": -1,
        "seed": 0,
        "bond": 0.01,
    }
    choices: ClassVar[Mapping[str, tuple[str, ...]]] = {"decomposition": ("coacd", "none")}

    @classmethod
    def check_options(cls, options: dict[str, Any]) -> None:
        """Range checks: threshold in [0.01, 1], max_parts -1 or ≥ 1, seed ≥ 0,
        bond in [0, 1)."""
        checks = [
            ("threshold", 0.01 <= options["threshold"] <= 1.0, "must be in [0.01, 1]"),
            (
                "max_parts",
                options["max_parts"] == -1 or options["max_parts"] >= 1,
                "must be -1 (no cap) or at least 1",
            ),
            ("seed", options["seed"] >= 0, "must be a non-negative integer"),
            ("bond", 0.0 <= options["bond"] < 1.0, "must be in [0, 1) (0: no bonding necks)"),
        ]
        for key, ok, rule in checks:
            if not ok:
                raise ConfigError(f"[{cls.name}] {key} = {options[key]!r}: {rule}")

    def prepare(self, shape: Shape) -> ExactBody:
        """Decompose ``shape`` into convex parts (cached), or keep its mesh."""
        if self.options["decomposition"] == "none":
            return ExactBody(shape, None)
        parts = convex_parts(
            shape,
            threshold=self.options["threshold"],
            max_parts=self.options["max_parts"],
            seed=self.options["seed"],
            cache=ArrayCache("coacd", root=self.cache_root),
        )
        return ExactBody(shape, parts)

    def new_scene(self) -> ExactScene:
        """Return an empty scene."""
        return ExactScene()

    def describe(self, body: ExactBody) -> dict[str, Any]:
        """Decomposition facts: method, number of parts, total part hull volume over the
        mesh volume (the decomposition's error, counting parts' mutual overlaps) and the
        union of the parts over the mesh volume."""
        volume = body.shape.volume
        if body.parts is None:
            return {
                "decomposition": "none",
                "n_parts": 1,
                "n_triangles": len(body.shape.mesh.faces),
            }
        return {
            "decomposition": body.parts.method,
            "n_parts": len(body.parts),
            "hull_volume_ratio": float(body.parts.volumes.sum()) / volume,
            "union_volume_ratio": body.parts.union_volume / volume,
        }

    def export(
        self,
        aggregate: Aggregate,
        bodies: Mapping[ShapeSpec, ExactBody],
        out_dir: Path,
        target: PrintTarget | None = None,
    ) -> dict[str, Any]:
        """Write ``aggregate.stl`` (model units) and, unless ``target.enabled`` is false,
        ``aggregate_print.stl``/``.3mf`` (millimetres) from one printable solid; return
        the print report."""
        report = export_aggregate(
            aggregate,
            {spec: body.shape for spec, body in bodies.items()},
            Path(out_dir),
            bond=self.options["bond"],
            target=target,
        )
        return {"printable": report.to_dict()}
