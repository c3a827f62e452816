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
    from scarlet.plots import length_unit_label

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
    """The summary line of the fractal dimension: the value with its 95 % interval, or
    why there is none."""
    value = doc.get("fractal_dimension")
    if value is None:
        note = doc.get("fractal_dimension_note")
        return [f"  D_f          none: {note}"] if note else []
    low, high = doc["fractal_dimension_ci95"]
    return [f"  D_f          {value:.3f} (95 % interval {low:.3f}–{high:.3f}, mass–radius fit)"]
