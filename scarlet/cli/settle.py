"""``scarlet settle DIR --fluid NAME``: the aggregate in its fluid, its print in a column.

For a saved output folder this prints the aggregate's terminal velocity in the fluid of
its ``[settling]`` table (air by default), the predicted terminal velocity and Reynolds
number of its print (``[print] size_mm`` and ``density``, or the flags) in the named
liquid, and the print size at which the print would settle at the aggregate's Reynolds
number — the size a settling-column experiment needs to test the model at the same
flow regime.
"""

from __future__ import annotations

import argparse
import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from scarlet.errors import ScarletError
from scarlet.placements import Aggregate, ShapeSpec
from scarlet.printing.target import PrintTarget
from scarlet.settling.options import SettlingConfig
from scarlet.shapes.shape import Shape

#: ``[settling]`` fields the command takes as flags, and how messages name them.
_COLUMN_FLAGS = {
    "fluid": "--fluid",
    "temperature_K": "--temperature",
    "pressure_Pa": "--pressure",
    "density": "--fluid-density",
    "viscosity": "--fluid-viscosity",
    "law": "--law",
}


def configure_settle_parser(p: argparse.ArgumentParser) -> None:
    """The flags of ``scarlet settle``."""
    from scarlet.settling.drag import LAWS
    from scarlet.settling.fluid import fluid_names

    p.add_argument("folder", type=Path, help="a saved output folder")
    p.add_argument(
        "--fluid",
        help=f"the settling column's fluid: {', '.join(fluid_names())} (default: water; "
        "a label with --fluid-density and --fluid-viscosity)",
    )  # fmt: skip
    p.add_argument("--temperature", type=float, metavar="K", help="air temperature (K)")
    p.add_argument("--pressure", type=float, metavar="PA", help="air pressure (Pa)")
    p.add_argument("--fluid-density", type=float, metavar="KG_M3",
                   help="the column fluid's density (with --fluid-viscosity)")  # fmt: skip
    p.add_argument("--fluid-viscosity", type=float, metavar="PA_S",
                   help="the column fluid's dynamic viscosity (with --fluid-density)")  # fmt: skip
    p.add_argument("--law", choices=list(LAWS),
                   help="drag law (default: the saved [settling] law)")  # fmt: skip
    p.add_argument("--print-size", type=float, metavar="MM",
                   help="longest side of the print (default: saved [print] size_mm)")  # fmt: skip
    p.add_argument("--print-density", type=float, metavar="KG_M3",
                   help="print material density (default: the saved [print] density)")  # fmt: skip
    p.add_argument("--shadow", action="store_true",
                   help="also sample the solid's mean projected area over orientations "
                   "(rays; seconds per million triangles)")  # fmt: skip
    p.add_argument("--json", action="store_true", help="print JSON")


def settle_folder(
    folder: str | Path,
    column: dict[str, Any],
    print_settings: dict[str, Any] | None = None,
    column_labels: dict[str, str] | None = None,
    print_labels: dict[str, str] | None = None,
    shadow: bool = False,
) -> dict[str, Any]:
    """The aggregate's and its print's settling, as ``scarlet settle`` reports them.

    Parameters
    ----------
    folder
        A saved output folder (metrics.json with the mass, placements.json).
    column
        ``[settling]`` fields of the column's fluid (``fluid``, ``temperature_K``, …,
        ``law``); the saved ``[settling]`` gives gravity and the default law.
    print_settings
        ``[print]`` fields overriding the saved ones (``size_mm``, ``density``).
    column_labels, print_labels
        How error messages name the fields given as flags.
    shadow
        Also sample the solid's (non-convex) mean projected area over orientations
        (:func:`scarlet.settling.descriptors.mean_projected_area`).

    Raises
    ------
    ScarletError
        For a folder without metrics or mass, or a bad fluid or print field (naming it).
    """
    from scarlet.config.build_config import print_target
    from scarlet.output.folder_state import read_metrics
    from scarlet.output.saved import load_saved
    from scarlet.settling.aggregate import mesh_points, require_mass
    from scarlet.settling.options import SETTLING, settling_config

    base = Path(folder)
    metrics = read_metrics(base)
    if metrics is None:
        raise ScarletError(f"{base}: no readable metrics.json (not a scarlet output folder)")
    mass = require_mass(metrics, str(base / "metrics.json"))
    aggregate, config, shapes = load_saved(base)
    saved = config.get("settling", {})
    law = column.get("law") or settling_config(saved).law
    own = settling_config({**saved, "law": law})
    fields = {"gravity": own.gravity, **{k: v for k, v in column.items() if v is not None}}
    in_column = SettlingConfig(**SETTLING.resolve({**fields, "law": law}, labels=column_labels))
    target = print_target({**config.get("print", {}), **(print_settings or {})}, print_labels)
    unit = float(config.get("material", {}).get("length_unit", 1e-6))
    points = mesh_points(aggregate, shapes)
    volume_solid = float(metrics.get("volume_solid") or sum(
        shapes[p.shape].volume * p.scale**3 for p in aggregate.placements))  # fmt: skip
    in_air = _aggregate_block(metrics, mass, volume_solid, unit, own, aggregate, shapes, points)
    if shadow:
        from scarlet.settling.descriptors import mean_projected_area
        from scarlet.shapes.placed_meshes import placed_meshes

        area, error = mean_projected_area(placed_meshes(aggregate, shapes))
        in_air["solid_projected_area"] = {"value": area, "uncertainty": error}
    smallest = min(shapes[p.shape].feret * p.scale for p in aggregate.placements)
    printed = _print_block(points, volume_solid, smallest, target, in_column,
                           in_air["settling"]["reynolds"])  # fmt: skip
    return {"folder": str(base), "aggregate": in_air, "print": printed}


def _aggregate_block(
    metrics: Mapping[str, Any],
    mass: float,
    volume_solid: float,
    unit: float,
    settings: SettlingConfig,
    aggregate: Aggregate,
    shapes: Mapping[ShapeSpec, Shape],
    points: np.ndarray,
) -> dict[str, Any]:
    """The aggregate settling in its own ``[settling]`` fluid.

    Its envelope's descriptors come from the metrics, or from the mesh envelope for a
    folder written before they existed.
    """
    from scarlet.settling.aggregate import body_density, settle_body, shape_descriptors
    from scarlet.settling.descriptors import Descriptors

    shape = metrics.get("shape") or shape_descriptors(aggregate, shapes, points)
    porosity = float(metrics.get("porosity", 1.0 - volume_solid / shape["volume"]))
    fluid = settings.medium()
    density = body_density(mass / (volume_solid * unit**3), porosity, fluid)
    body = Descriptors.from_dict(shape).scaled(unit)
    return {"shape": shape, "porosity": porosity,
            "settling": settle_body(body, density, fluid, settings)}  # fmt: skip


def _print_block(
    points: np.ndarray,
    volume_solid: float,
    smallest: float,
    target: PrintTarget,
    settings: SettlingConfig,
    reynolds: float,
) -> dict[str, Any]:
    """The print settling in the column's fluid, and the size matching ``reynolds``.

    The print is the mesh solid at ``target``'s size and density; a note says when the
    matching size is too small to print.
    """
    from scarlet.settling.aggregate import print_settling
    from scarlet.settling.descriptors import envelope_descriptors

    envelope = envelope_descriptors(points)
    extent = float(np.ptp(points, axis=0).max())
    porosity = 1.0 - volume_solid / envelope.volume
    printed = print_settling(envelope, extent, porosity, target.density, target.size_mm,
                             settings.medium(), settings, reynolds)  # fmt: skip
    notes = []
    if printed.matching_size_mm is not None:
        finest = smallest * printed.matching_size_mm / extent
        if finest < target.min_feature_mm:
            notes.append(
                f"at {printed.matching_size_mm:.3g} mm the smallest particle is "
                f"{finest:.2g} mm, below [print] min_feature_mm = {target.min_feature_mm:g}: "
                "a more viscous liquid needs a larger, printable size"
            )
    return {
        "size_mm": printed.size_mm,
        "material_density": target.density,
        "porosity": porosity,
        "settling": printed.settling.to_dict(),
        "matching_size_mm": printed.matching_size_mm,
        "notes": notes,
    }


def run_settle_command(args: argparse.Namespace) -> int:
    """Run ``scarlet settle``."""
    from scarlet.cli.report_text import unit_of
    from scarlet.cli.settling_text import print_size_line, settling_lines, shadow_lines
    from scarlet.output.folder_state import read_metrics

    custom = args.fluid_density is not None or args.fluid_viscosity is not None
    column = {
        "fluid": args.fluid or ("custom" if custom else "water"),
        "temperature_K": args.temperature,
        "pressure_Pa": args.pressure,
        "density": args.fluid_density,
        "viscosity": args.fluid_viscosity,
        "law": args.law,
    }
    flags = (("size_mm", args.print_size), ("density", args.print_density))
    print_settings = {key: value for key, value in flags if value is not None}
    report = settle_folder(args.folder, column, print_settings, _COLUMN_FLAGS,
                           {"size_mm": "--print-size", "density": "--print-density"},
                           shadow=args.shadow)  # fmt: skip
    if args.json:
        print(json.dumps(report, indent=2))
        return 0
    printed = report["print"]
    lines = [
        f"{report['folder']}:",
        *settling_lines(report["aggregate"]["settling"], "aggregate"),
        *shadow_lines(report["aggregate"], unit_of(read_metrics(args.folder) or {})),
        f"  print of {printed['size_mm']:g} mm at {printed['material_density']:g} kg/m³:",
        *settling_lines({**printed["settling"], "velocity_by_law": {}}, "print"),
        print_size_line(
            printed["matching_size_mm"],
            report["aggregate"]["settling"]["reynolds"],
            printed["settling"]["fluid"]["name"],
        ),
        *(f"  note: {note}" for note in printed["notes"]),
    ]
    print("\n".join(lines))
    return 0
