"""Numbers as the command line prints them: every length, volume and time with its unit.

A build or a saved aggregate knows its length unit (``[material] length_unit``, metres
per unit); a bare mesh file does not, and its lengths are printed in "mesh units".
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from typing import Any

MESH_UNITS = "mesh units"
#: Phases of a build in the order they run (``metrics.json`` ``timings_s``).
PHASES = ("preprocessing", "placement", "outputs", "pictures", "export")


def unit_of(doc: Mapping[str, Any]) -> str:
    """The length unit of a ``metrics.json`` document (``"µm"``), or "mesh units"."""
    from scarlet.config.units import length_unit_label

    metres = doc.get("config", {}).get("material", {}).get("length_unit")
    return length_unit_label(float(metres)) if metres else MESH_UNITS


def length(value: float, unit: str) -> str:
    """A length with its unit: ``"270.4 µm"``."""
    return f"{value:.4g} {unit}"


def volume(value: float, unit: str) -> str:
    """A volume with its unit: ``"1.2e+07 µm³"`` (or ``"... mesh units³"``)."""
    return f"{value:.4g} {unit}³"


def phase_times(doc: Mapping[str, Any]) -> Iterator[tuple[str, float]]:
    """(phase, seconds) of a build's phases that ran, in order."""
    timings = doc.get("timings_s", {})
    for phase in PHASES:
        if phase in timings:
            yield phase, float(timings[phase])


def fractal_lines(doc: Mapping[str, Any]) -> list[str]:
    """The summary line of the fractal dimension.

    The value with its 95 % interval, or
    why there is none.
    """
    value = doc.get("fractal_dimension")
    if value is None:
        note = doc.get("fractal_dimension_note")
        return [f"  D_f          none: {note}"] if note else []
    low, high = doc["fractal_dimension_ci95"]
    return [f"  D_f          {value:.3f} (95 % interval {low:.3f}–{high:.3f}, mass–radius fit)"]


#: Report keys that are lengths (power 1), areas (2) or volumes (3), for :func:`with_units`.
DIMENSIONS = {
    "feret": 1,
    "axes": 1,
    "equivalent_diameter": 1,
    "volume_equivalent_diameter": 1,
    "radius_of_gyration": 1,
    "radius": 1,
    "surface_area": 2,
    "volume": 3,
    "hull_volume": 3,
    "particle_volume": 3,
    "overlap_volume": 3,
    "union_volume": 3,
}
_POWERS = {1: "", 2: "²", 3: "³"}


def with_units(report: Mapping[str, Any], unit: str) -> dict[str, Any]:
    """A copy of a (nested) report with its lengths, areas and volumes in units.

    A copy of a (nested) report with every length, area and volume written with its
    unit, and the overlap volume also as a fraction of the solid volume.
    """
    out: dict[str, Any] = {}
    for key, value in report.items():
        power = DIMENSIONS.get(key)
        if isinstance(value, Mapping):
            out[key] = with_units(value, unit)
        elif power and isinstance(value, int | float) and not isinstance(value, bool):
            out[key] = f"{value:.6g} {unit}{_POWERS[power]}"
        elif power and isinstance(value, list | tuple):
            out[key] = ", ".join(f"{v:.6g}" for v in value) + f" {unit}{_POWERS[power]}"
        else:
            out[key] = value
        solid = report.get("particle_volume")
        if key == "overlap_volume" and isinstance(solid, int | float) and solid > 0:
            out["overlap_fraction"] = f"{100.0 * float(value) / solid:.3g} % of the solid volume"
    return out


def format_report(report: dict[str, Any], indent: int = 0) -> str:
    """A (nested) report as aligned ``key value`` lines, sub-reports indented."""
    lines = []
    for key, value in report.items():
        pad = " " * indent
        if isinstance(value, dict):
            lines.append(f"{pad}{key}:")
            lines.append(format_report(value, indent + 2))
        elif isinstance(value, float):
            lines.append(f"{pad}{key:<22} {value:.6g}")
        else:
            lines.append(f"{pad}{key:<22} {value}")
    return "\n".join(lines)
