"""The fluids an aggregate or its print settles in: air, and the liquids of settling columns.

Air at a temperature and pressure takes its density (ideal gas, M = 28.9644 g/mol) and
viscosity (Sutherland's law) from the U.S. Standard Atmosphere 1976 as the ``fluids``
library implements it (:class:`fluids.atmosphere.ATMOSPHERE_1976`). The liquids are
tabulated at the temperature of their data:

* ``water`` at 20 °C: 998.21 kg/m³, 1.0016 mPa·s (IAPWS-95 / IAPWS 2008 viscosity);
* ``glycerol`` (anhydrous) at 20 °C: 1261 kg/m³, 1.412 Pa·s (Segur & Oberstar 1951);
* ``silicone-oil-<N>cSt``: a polydimethylsiloxane oil of kinematic viscosity N cSt at
  25 °C, as such oils are sold (0.65 to 100,000 cSt), with the density of that grade
  interpolated in log-viscosity from manufacturers' data sheets (0.76 g/cm³ for 0.65 cSt,
  0.913 for 5, 0.960 for 50, 0.965 for 100, 0.970 from 350, 0.977 at 100,000 cSt).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

import numpy as np

from scarlet.errors import ConfigError

#: Standard conditions of the default air (20 °C, one atmosphere).
STANDARD_TEMPERATURE_K = 293.15
STANDARD_PRESSURE_PA = 101_325.0
#: Standard gravity (m/s²).
STANDARD_GRAVITY = 9.80665

#: Tabulated liquids: density (kg/m³), dynamic viscosity (Pa·s), conditions.
LIQUIDS: dict[str, tuple[float, float, str]] = {
    "water": (998.21, 1.0016e-3, "water at 20 °C"),
    "glycerol": (1261.0, 1.412, "anhydrous glycerol at 20 °C"),
}
#: Silicone (PDMS) oils: kinematic viscosity (cSt) → density (kg/m³) at 25 °C.
_SILICONE_GRADES = np.array(
    [
        (0.65, 761.0),
        (1.0, 818.0),
        (5.0, 913.0),
        (10.0, 935.0),
        (20.0, 950.0),
        (50.0, 960.0),
        (100.0, 965.0),
        (350.0, 970.0),
        (1000.0, 970.0),
        (10_000.0, 975.0),
        (100_000.0, 977.0),
    ]
)
_SILICONE_NAME = re.compile(r"silicone(?:[-_ ]?oil)?[-_ ]?(\d+(?:\.\d*)?)\s*(?:cst)?", re.I)


@dataclass(frozen=True)
class Fluid:
    """A Newtonian fluid at rest.

    Attributes
    ----------
    name
        How the user named it (``air``, ``water``, ``silicone-oil-100cSt``, ``custom``).
    density
        Mass density ρ_f (kg/m³).
    viscosity
        Dynamic viscosity μ (Pa·s).
    description
        The conditions of the values (temperature, pressure, source).
    """

    name: str
    density: float
    viscosity: float
    description: str = ""

    def __post_init__(self) -> None:
        for field, value, unit in (("density", self.density, "kg/m³"),
                                   ("viscosity", self.viscosity, "Pa·s")):  # fmt: skip
            if not (math.isfinite(value) and value > 0):
                raise ConfigError(
                    f"fluid {self.name!r}: {field} = {value!r} must be a positive number ({unit})"
                )

    def to_dict(self) -> dict[str, float | str]:
        """Plain values, for metrics.json."""
        return {
            "name": self.name,
            "density": self.density,
            "viscosity": self.viscosity,
            "description": self.description,
        }


def air(
    temperature_K: float = STANDARD_TEMPERATURE_K, pressure_Pa: float = STANDARD_PRESSURE_PA
) -> Fluid:
    """Dry air at ``temperature_K`` and ``pressure_Pa`` (U.S. Standard Atmosphere 1976).

    Raises
    ------
    ConfigError
        For a non-positive temperature or pressure.
    """
    from fluids.atmosphere import ATMOSPHERE_1976

    if not (math.isfinite(temperature_K) and temperature_K > 0):
        raise ConfigError(f"air: temperature_K = {temperature_K!r} must be above 0 K")
    if not (math.isfinite(pressure_Pa) and pressure_Pa > 0):
        raise ConfigError(f"air: pressure_Pa = {pressure_Pa!r} must be a positive pressure (Pa)")
    return Fluid(
        "air",
        float(ATMOSPHERE_1976.density(temperature_K, pressure_Pa)),
        float(ATMOSPHERE_1976.viscosity(temperature_K)),
        f"dry air at {temperature_K:g} K and {pressure_Pa:g} Pa (US Standard Atmosphere 1976)",
    )


def silicone_oil(centistokes: float) -> Fluid:
    """A PDMS silicone oil of kinematic viscosity ``centistokes`` cSt at 25 °C."""
    low, high = _SILICONE_GRADES[0, 0], _SILICONE_GRADES[-1, 0]
    if not low <= centistokes <= high:
        raise ConfigError(
            f"silicone oil of {centistokes:g} cSt: grades from {low:g} to {high:g} cSt are "
            "tabulated; give the oil's density and viscosity instead"
        )
    density = float(
        np.interp(np.log(centistokes), np.log(_SILICONE_GRADES[:, 0]), _SILICONE_GRADES[:, 1])
    )
    return Fluid(
        f"silicone-oil-{centistokes:g}cSt",
        density,
        centistokes * 1e-6 * density,
        f"PDMS silicone oil of {centistokes:g} cSt at 25 °C",
    )


def fluid_names() -> list[str]:
    """The names :func:`named_fluid` knows (the silicone oils as a pattern)."""
    return ["air", *LIQUIDS, "silicone-oil-<N>cSt"]


def named_fluid(
    name: str,
    temperature_K: float = STANDARD_TEMPERATURE_K,
    pressure_Pa: float = STANDARD_PRESSURE_PA,
) -> Fluid:
    """The fluid called ``name`` (air at the given conditions, or a tabulated liquid).

    Raises
    ------
    ConfigError
        For an unknown name (the message lists the known ones).
    """
    key = name.strip().lower()
    if key == "air":
        return air(temperature_K, pressure_Pa)
    if key in LIQUIDS:
        density, viscosity, description = LIQUIDS[key]
        return Fluid(key, density, viscosity, description)
    match = _SILICONE_NAME.fullmatch(key)
    if match:
        return silicone_oil(float(match.group(1)))
    raise ConfigError(
        f"unknown fluid {name!r}: known fluids are {', '.join(fluid_names())} "
        "(or give density and viscosity)"
    )
