"""The ``[settling]`` config table: the fluid, gravity and drag law of the settling metrics."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from scarlet.config.options import Option, OptionTable
from scarlet.errors import ConfigError
from scarlet.settling.drag import DEFAULT_LAW, LAWS
from scarlet.settling.fluid import (
    STANDARD_GRAVITY,
    STANDARD_PRESSURE_PA,
    STANDARD_TEMPERATURE_K,
    Fluid,
    fluid_names,
    named_fluid,
)


@dataclass(frozen=True)
class SettlingConfig:
    """How the terminal velocity of an aggregate is computed.

    Attributes
    ----------
    fluid
        A fluid name (:func:`scarlet.settling.fluid.named_fluid`), or any label when
        ``density`` and ``viscosity`` are given.
    temperature_K, pressure_Pa
        Conditions of air (``None``: 20 °C and one atmosphere).
    density, viscosity
        Explicit fluid properties (kg/m³, Pa·s), both or neither.
    gravity
        Gravitational acceleration (m/s²).
    law
        The drag law (:data:`scarlet.settling.drag.LAWS`).
    """

    fluid: str = "air"
    temperature_K: float | None = None  # noqa: N815 - the config field's name
    pressure_Pa: float | None = None  # noqa: N815
    density: float | None = None
    viscosity: float | None = None
    gravity: float = STANDARD_GRAVITY
    law: str = DEFAULT_LAW

    def medium(self) -> Fluid:
        """The fluid these settings describe."""
        if self.density is not None and self.viscosity is not None:
            return Fluid(self.fluid, self.density, self.viscosity, "given density and viscosity")
        return named_fluid(
            self.fluid,
            self.temperature_K if self.temperature_K is not None else STANDARD_TEMPERATURE_K,
            self.pressure_Pa if self.pressure_Pa is not None else STANDARD_PRESSURE_PA,
        )


def _fluid_properties(fields: Mapping[str, Any], name: Callable[[str], str]) -> str | None:
    """Check the fluid fields of a ``[settling]`` table together.

    Density and viscosity come together; a temperature or pressure is for air only;
    without them the fluid must be one with tabulated properties.
    """
    given = [key for key in ("density", "viscosity") if fields.get(key) is not None]
    if len(given) == 1:
        missing = "viscosity" if given == ["density"] else "density"
        return f"{name(given[0])} is given without {name(missing)}: give both, or neither"
    conditions = [k for k in ("temperature_K", "pressure_Pa") if fields.get(k) is not None]
    if conditions and (given or str(fields.get("fluid", "air")).lower() != "air"):
        return (
            f"{name(conditions[0])} applies to air only (liquids are tabulated at their "
            "data's temperature): remove it, or give the fluid's density and viscosity"
        )
    if not given:
        try:
            named_fluid(str(fields.get("fluid", "air")))
        except ConfigError as exc:
            return f"{name('fluid')}: {exc}"
    return None


SETTLING = OptionTable(
    "[settling]",
    (
        Option("fluid", str, "air", "the fluid: " + ", ".join(fluid_names())
               + "; any label with density and viscosity"),
        Option("temperature_K", float, None, "air temperature (default 293.15 K)", unit="K",
               low=0.0, low_open=True, rule="must be above 0 K"),
        Option("pressure_Pa", float, None, "air pressure (default 101325 Pa)", unit="Pa",
               low=0.0, low_open=True, rule="must be a positive pressure (Pa)"),
        Option("density", float, None, "fluid density, with viscosity", unit="kg/m³",
               low=0.0, low_open=True, rule="must be positive (kg/m³)"),
        Option("viscosity", float, None, "fluid dynamic viscosity, with density", unit="Pa·s",
               low=0.0, low_open=True, rule="must be positive (Pa·s)"),
        Option("gravity", float, STANDARD_GRAVITY, "gravitational acceleration", unit="m/s²",
               low=0.0, low_open=True, rule="must be positive (m/s²)"),
        Option("law", str, DEFAULT_LAW, "drag law", choices=tuple(LAWS)),
    ),
    "Terminal settling velocity of the aggregate in metrics.json (docs/settling.md).",
    rules=(_fluid_properties,),
)  # fmt: skip


def settling_config(table: Mapping[str, Any]) -> SettlingConfig:
    """The settings of a ``[settling]`` table, checked against :data:`SETTLING`.

    Raises
    ------
    ConfigError
        Naming the field.
    """
    return SettlingConfig(**SETTLING.resolve(table))
