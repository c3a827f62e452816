"""Terminal settling velocity: the force balance solved for the Reynolds number.

A body of envelope volume V = π·d_eq³/6 and effective density ρ_b (its solid and the
fluid in its pores, over V) falls steadily when its buoyant weight equals the drag,

    (ρ_b − ρ_f)·g·V = ½·ρ_f·v²·C_D(Re)·π·d_eq²/4,    Re = ρ_f·v·d_eq/μ.

Multiplying by Re² removes v: C_D(Re)·Re² = (4/3)·ρ_f·|ρ_b − ρ_f|·g·d_eq³/μ², the Best
number, whose left side grows monotonically with Re for every law here. It is solved for
log Re by a bracketed root finder (:func:`scipy.optimize.brentq`) to round-off, so the
result does not depend on a starting guess or an iteration count. A body lighter than
the fluid rises: its velocity is negative.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from scipy.optimize import brentq

from scarlet.errors import ScarletError
from scarlet.settling.descriptors import Descriptors
from scarlet.settling.drag import DEFAULT_LAW, DragLaw, drag_law
from scarlet.settling.fluid import STANDARD_GRAVITY, Fluid

#: Upper Reynolds number of the Stokes regime and lower one of the Newton regime.
STOKES_LIMIT = 0.1
NEWTON_LIMIT = 1000.0
#: Above it, the drag crisis (no sub-critical law holds).
CRITICAL_REYNOLDS = 3e5
#: The bracket of log10 Re searched for the root.
_LOG_RE_BRACKET = (-20.0, 9.0)


def regime(reynolds: float) -> str:
    """The flow regime at ``reynolds``.

    ``Stokes`` (Re < 0.1), ``intermediate``, ``Newton`` (10³ ≤ Re < 3·10⁵) or
    ``supercritical``.
    """
    if reynolds < STOKES_LIMIT:
        return "Stokes"
    if reynolds < NEWTON_LIMIT:
        return "intermediate"
    if reynolds < CRITICAL_REYNOLDS:
        return "Newton"
    return "supercritical"


def stokes_velocity(diameter: float, excess_density: float, fluid: Fluid, gravity: float) -> float:
    """V = Δρ·g·d²/(18·μ): the analytic velocity of a sphere in creeping flow (m/s)."""
    return excess_density * gravity * diameter**2 / (18.0 * fluid.viscosity)


@dataclass(frozen=True)
class Settling:
    """The steady fall of a body in a fluid.

    Attributes
    ----------
    velocity
        Terminal velocity (m/s), positive downwards (negative: the body rises).
    reynolds
        Re = ρ_f·|v|·d_eq/μ.
    drag_coefficient
        C_D at that Re (on the area π·d_eq²/4); ``None`` for a neutrally buoyant body.
    regime
        See :func:`regime`.
    law
        The drag law's name.
    body_density
        Effective density of the body over its envelope (kg/m³).
    diameter
        d_eq (m).
    fluid
        The fluid.
    notes
        Where the result is outside the law's range of validity, why.
    """

    velocity: float
    reynolds: float
    drag_coefficient: float | None
    regime: str
    law: str
    body_density: float
    diameter: float
    fluid: Fluid
    notes: tuple[str, ...] = ()

    def to_dict(self) -> dict[str, object]:
        """Plain values, for metrics.json."""
        return {
            "velocity": self.velocity,
            "reynolds": self.reynolds,
            "drag_coefficient": self.drag_coefficient,
            "regime": self.regime,
            "law": self.law,
            "body_density": self.body_density,
            "diameter": self.diameter,
            "fluid": self.fluid.to_dict(),
            "notes": list(self.notes),
        }


def terminal_velocity(
    body: Descriptors,
    body_density: float,
    fluid: Fluid,
    gravity: float = STANDARD_GRAVITY,
    law: DragLaw | str = DEFAULT_LAW,
) -> Settling:
    """Terminal velocity of ``body`` (lengths in metres) in ``fluid``.

    Parameters
    ----------
    body
        Descriptors of the body's envelope, in metres.
    body_density
        Its effective density over the envelope volume (kg/m³), pore fluid included.
    fluid
        The fluid at rest.
    gravity
        Gravitational acceleration (m/s²).
    law
        A drag law or its name (:data:`scarlet.settling.drag.LAWS`).

    Raises
    ------
    ScarletError
        For a non-positive density or gravity, or a Reynolds number beyond every law.
    """
    law = drag_law(law) if isinstance(law, str) else law
    if not (math.isfinite(body_density) and body_density > 0):
        raise ScarletError(f"settling: body density {body_density!r} must be positive (kg/m³)")
    if not (math.isfinite(gravity) and gravity > 0):
        raise ScarletError(f"[settling] gravity = {gravity!r} must be positive (m/s²)")
    diameter = body.equivalent_diameter
    excess = body_density - fluid.density
    ratio = body_density / fluid.density
    common = {"law": law.name, "body_density": body_density, "diameter": diameter,
              "fluid": fluid}  # fmt: skip
    if excess == 0:
        notes = ("neutrally buoyant: it neither settles nor rises",)
        return Settling(0.0, 0.0, None, "Stokes", notes=notes, **common)
    best = 4.0 / 3.0 * fluid.density * abs(excess) * gravity * diameter**3 / fluid.viscosity**2

    def residual(log_re: float) -> float:
        re = 10.0**log_re
        return math.log(law.coefficient(re, body, ratio)) + 2.0 * math.log(re) - math.log(best)

    low, high = _LOG_RE_BRACKET
    if residual(high) < 0:
        raise ScarletError(
            f"settling: Re would exceed 1e{high:g} (d_eq = {diameter:.3g} m in {fluid.name}); "
            "no drag law applies"
        )
    if residual(low) > 0:
        raise ScarletError(
            f"settling: Re would be below 1e{low:g} (d_eq = {diameter:.3g} m); check the units"
        )
    reynolds = 10.0 ** brentq(residual, low, high, xtol=1e-13, rtol=1e-15)
    coefficient = law.coefficient(reynolds, body, ratio)
    speed = reynolds * fluid.viscosity / (fluid.density * diameter)
    notes = [note for note in (law.validity(reynolds, body, ratio),) if note]
    if excess < 0:
        notes.append(f"lighter than {fluid.name}: it rises")
    return Settling(
        math.copysign(speed, excess), reynolds, coefficient, regime(reynolds), notes=tuple(notes),
        **common,
    )  # fmt: skip
