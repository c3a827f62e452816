"""The settling velocity an observed size and density imply: for ``scarlet fit``.

The study measured 27Sk21's settling velocity and size in high-speed video and derived
its density from them (Rossi & Bonadonna 2021, Table 1), but it reports the size and the
density, not the velocity. :func:`implied_velocity` inverts that step: the terminal
velocity of a body of the observed size and density under a drag law, with a given
shape, and its uncertainty propagated to first order from the size's and the density's
(independent, one standard deviation each; the partial derivatives by central
differences).
"""

from __future__ import annotations

import math

from scarlet.settling.descriptors import Descriptors
from scarlet.settling.drag import DEFAULT_LAW
from scarlet.settling.fluid import STANDARD_GRAVITY, Fluid
from scarlet.settling.terminal import terminal_velocity

#: Relative step of the central differences.
_STEP = 1e-4


def implied_velocity(
    size: float,
    size_sd: float,
    density: float,
    density_sd: float,
    shape: Descriptors,
    fluid: Fluid,
    porosity: float = 0.0,
    gravity: float = STANDARD_GRAVITY,
    law: str = DEFAULT_LAW,
) -> tuple[float, float]:
    """Terminal velocity (m/s) of an observed aggregate, and its standard deviation.

    Parameters
    ----------
    size, size_sd
        Volume-equivalent diameter d_eq and its s.d. (m).
    density, density_sd
        Bulk density of the aggregate and its s.d. (kg/m³).
    shape
        The body's shape (any scale: it is scaled to d_eq = ``size``).
    fluid
        The fluid (air for 27Sk21).
    porosity
        Porosity of the aggregate: the fluid in its pores adds ρ_f·φ to the body density.
    gravity, law
        Gravitational acceleration and drag law.
    """

    def velocity(d: float, rho: float) -> float:
        body = shape.scaled(d / shape.equivalent_diameter)
        return terminal_velocity(body, rho + fluid.density * porosity, fluid, gravity,
                                 law).velocity  # fmt: skip

    value = velocity(size, density)
    by_size = (velocity(size * (1 + _STEP), density) - velocity(size * (1 - _STEP), density)) / (
        2 * _STEP * size)  # fmt: skip
    by_density = (velocity(size, density * (1 + _STEP)) - velocity(size, density * (1 - _STEP))) / (
        2 * _STEP * density
    )
    return value, math.hypot(by_size * size_sd, by_density * density_sd)
