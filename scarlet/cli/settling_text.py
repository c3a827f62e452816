"""The settling lines of the command-line summaries (``build``, ``evaluate``, ``settle``)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from scarlet.cli.report_text import length


def shape_line(shape: Mapping[str, Any] | None, unit: str) -> list[str]:
    """``L × I × S``, elongation, flatness and sphericity, as one summary line."""
    if not shape:
        return []
    return [
        f"  shape        L×I×S {shape['length']:.4g} × {shape['width']:.4g} × "
        f"{shape['thickness']:.4g} {unit}, e {shape['elongation']:.3f}, "
        f"f {shape['flatness']:.3f}, Ψ {shape['sphericity']:.3f}"
    ]


def settling_text(block: Mapping[str, Any]) -> str:
    """``1.72 m/s in air (bagheri-bonadonna: Re 61, C_D 1.30, intermediate)``."""
    direction = "rises at" if block["velocity"] < 0 else ""
    coefficient = block.get("drag_coefficient")
    facts = f"Re {block['reynolds']:.3g}" + (
        f", C_D {coefficient:.3g}" if coefficient is not None else ""
    )
    return (
        f"{direction}{' ' if direction else ''}{abs(block['velocity']):.4g} m/s in "
        f"{block['fluid']['name']} ({block['law']}: {facts}, {block['regime']})"
    )


def settling_lines(block: Mapping[str, Any] | None, label: str = "settling") -> list[str]:
    """The settling velocity, the other laws' velocities and the notes, as summary lines."""
    if not block:
        return []
    others = ", ".join(
        f"{law} {velocity:.4g}"
        for law, velocity in block.get("velocity_by_law", {}).items()
        if law != block["law"]
    )
    lines = [f"  {label:<12} {settling_text(block)}"]
    if others:
        lines.append(f"  {'':<12} other laws: {others} m/s")
    lines.extend(f"  {'':<12} note: {note}" for note in block.get("notes", []))
    return lines


def print_size_line(size_mm: float | None, reynolds: float, fluid: str) -> str:
    """Which print size has the aggregate's Reynolds number in the column's fluid."""
    if size_mm is None:
        return f"  no print size reaches the aggregate's Re {reynolds:.3g} in {fluid}"
    return (
        f"  a print of {length(size_mm, 'mm')} would settle in {fluid} at the aggregate's "
        f"Re {reynolds:.3g}"
    )


def shadow_lines(block: Mapping[str, Any], unit: str) -> list[str]:
    """The solid's sampled mean projected area beside the envelope's (``--shadow``)."""
    solid = block.get("solid_projected_area")
    if not solid:
        return []
    envelope = block["shape"]["projected_area"]
    return [
        f"  {'shadow':<12} solid {solid['value']:.4g} ± {solid['uncertainty']:.2g}, envelope "
        f"{envelope:.4g} {unit}² (mean projected areas; {solid['value'] / envelope:.3f} of it)"
    ]
