"""Drag laws of non-spherical particles: C_D as a function of Re, shape and density ratio.

Every law takes the particle Reynolds number Re = ρ_f·v·d_eq/μ on the volume-equivalent
diameter, and the drag coefficient is defined on the area π·d_eq²/4, so that the force
balance is the same for all of them (:mod:`scarlet.settling.terminal`).

* :class:`BagheriBonadonna` (Bagheri & Bonadonna 2016, Powder Technol. 301, 526–544),
  the default: all sub-critical regimes (Re < 3·10⁵), the shape entering through the
  Stokes and Newton form factors F_S = f·e^1.3·d_eq³/(L·I·S) and
  F_N = f²·e·d_eq³/(L·I·S) and the density ratio ρ' = ρ_p/ρ_f.
* :class:`Ganser` (Ganser 1993, Powder Technol. 77, 143–152): the shape through Wadell's
  sphericity Ψ and the projected-area diameter d_n (from the mean projected area);
  stated for Re·K_1·K_2 < 10⁵.
* :class:`StandardSphere`: the standard drag curve of a sphere of diameter d_eq (Clift,
  Grace & Weber 1978, as ``fluids.drag.Clift``; Re ≤ 10⁶), for comparison.

With e = f = 1 and d_eq³ = L·I·S both shape laws reduce to a sphere law of their own,
which lies below the standard drag curve at intermediate Re: with the published
constants, 18 % (Bagheri & Bonadonna) and 26 % (Ganser) below it at Re ≈ 100, and
13–25 % below over 10 < Re < 1000
(docs/settling.md; the validation family ``settling`` measures it).
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from typing import ClassVar

from scarlet.errors import ConfigError
from scarlet.settling.descriptors import Descriptors


class DragLaw(ABC):
    """A drag law: C_D(Re) of a body with given descriptors and density ratio."""

    #: The name a config or a command gives (``[settling] law``).
    name: ClassVar[str] = ""
    #: The publication.
    reference: ClassVar[str] = ""

    @abstractmethod
    def coefficient(self, reynolds: float, body: Descriptors, density_ratio: float) -> float:
        """The drag coefficient C_D at ``reynolds`` (on d_eq and the area π·d_eq²/4)."""

    @abstractmethod
    def validity(self, reynolds: float, body: Descriptors, density_ratio: float) -> str | None:
        """Why the law does not hold at this point, or ``None`` where it does."""


def _lis_ratio(body: Descriptors) -> float:
    """d_eq³ / (L·I·S): 1 for an ellipsoid, below 1 for bodies with corners."""
    return body.equivalent_diameter**3 / (body.length * body.width * body.thickness)


class BagheriBonadonna(DragLaw):
    """Bagheri & Bonadonna (2016): non-spherical particles in all sub-critical regimes.

    C_D = 24·k_S/Re·(1 + 0.125·(Re·k_N/k_S)^(2/3)) + 0.46·k_N / (1 + 5330/(Re·k_N/k_S)),
    with the Stokes correction k_S = (F_S^(1/3) + F_S^(−1/3))/2 and the Newton
    correction k_N = 10^(α₂·(−log F_N)^β₂), α₂ = 0.45 + 10/(exp(2.5·log ρ') + 30),
    β₂ = 1 − 37/(exp(3·log ρ') + 100) (decimal logarithms).
    """

    name: ClassVar[str] = "bagheri-bonadonna"
    reference: ClassVar[str] = "Bagheri & Bonadonna 2016, Powder Technol. 301, 526-544"
    #: Sub-critical regime of the data the law was fitted to.
    max_reynolds: ClassVar[float] = 3e5

    @staticmethod
    def corrections(body: Descriptors, density_ratio: float) -> tuple[float, float]:
        """k_S and k_N of ``body`` at density ratio ρ' = ρ_p/ρ_f."""
        ratio = _lis_ratio(body)
        stokes = body.flatness * body.elongation**1.3 * ratio
        newton = body.flatness**2 * body.elongation * ratio
        k_s = 0.5 * (stokes ** (1.0 / 3.0) + stokes ** (-1.0 / 3.0))
        log_ratio = math.log10(density_ratio)
        alpha = 0.45 + 10.0 / (math.exp(2.5 * log_ratio) + 30.0)
        beta = 1.0 - 37.0 / (math.exp(3.0 * log_ratio) + 100.0)
        k_n = 10.0 ** (alpha * max(-math.log10(newton), 0.0) ** beta)
        return k_s, k_n

    def coefficient(self, reynolds: float, body: Descriptors, density_ratio: float) -> float:
        """C_D of the formula in the class docstring."""
        k_s, k_n = self.corrections(body, density_ratio)
        scaled = reynolds * k_n / k_s
        return 24.0 * k_s / reynolds * (1.0 + 0.125 * scaled ** (2.0 / 3.0)) + 0.46 * k_n / (
            1.0 + 5330.0 / scaled
        )

    def validity(self, reynolds: float, body: Descriptors, density_ratio: float) -> str | None:
        """A note above the sub-critical range (Re > 3·10⁵)."""
        if reynolds > self.max_reynolds:
            return (
                f"Re = {reynolds:.3g} is above the sub-critical range (Re < 3e5) the "
                "Bagheri & Bonadonna law was fitted to"
            )
        return None


class Ganser(DragLaw):
    """Ganser (1993): non-spherical particles through sphericity and projected area.

    C_D = K₂·[24/(Re·K₁·K₂)·(1 + 0.1118·(Re·K₁·K₂)^0.6567) + 0.4305/(1 + 3305/(Re·K₁·K₂))]
    with the Stokes shape factor K₁ = (d_n/(3·d_eq) + 2/(3·√Ψ))⁻¹ and the Newton shape
    factor K₂ = 10^(1.8148·(−log Ψ)^0.5743); d_n is the diameter of the circle of the
    mean projected area (random orientation).
    """

    name: ClassVar[str] = "ganser"
    reference: ClassVar[str] = "Ganser 1993, Powder Technol. 77, 143-152"
    #: Ganser's stated range, Re·K₁·K₂ < 10⁵.
    max_scaled_reynolds: ClassVar[float] = 1e5

    @staticmethod
    def factors(body: Descriptors) -> tuple[float, float]:
        """K₁ and K₂ of ``body``."""
        projected_diameter = math.sqrt(4.0 * body.projected_area / math.pi)
        sphericity = min(body.sphericity, 1.0)
        k1 = 1.0 / (projected_diameter / (3.0 * body.equivalent_diameter) + 2.0 / (
            3.0 * math.sqrt(sphericity)))  # fmt: skip
        k2 = 10.0 ** (1.8148 * max(-math.log10(sphericity), 0.0) ** 0.5743)
        return k1, k2

    def coefficient(self, reynolds: float, body: Descriptors, density_ratio: float) -> float:
        """C_D of the formula in the class docstring."""
        k1, k2 = self.factors(body)
        scaled = reynolds * k1 * k2
        return k2 * (24.0 / scaled * (1.0 + 0.1118 * scaled**0.6567) + 0.4305 / (
            1.0 + 3305.0 / scaled))  # fmt: skip

    def validity(self, reynolds: float, body: Descriptors, density_ratio: float) -> str | None:
        """A note above Ganser's stated range (Re·K₁·K₂ > 10⁵)."""
        k1, k2 = self.factors(body)
        if reynolds * k1 * k2 > self.max_scaled_reynolds:
            return (
                f"Re·K1·K2 = {reynolds * k1 * k2:.3g} is above the range (1e5) Ganser's law "
                "was stated for"
            )
        return None


class StandardSphere(DragLaw):
    """The standard drag curve of a sphere of diameter d_eq (Clift, Grace & Weber 1978).

    The shape is ignored: this is the volume-equivalent sphere, for comparison.
    """

    name: ClassVar[str] = "standard-sphere"
    reference: ClassVar[str] = "standard drag curve, Clift, Grace & Weber 1978 (fluids.drag.Clift)"
    max_reynolds: ClassVar[float] = 1e6

    def coefficient(self, reynolds: float, body: Descriptors, density_ratio: float) -> float:
        """C_D of the standard curve at ``reynolds`` (the shape is ignored)."""
        from fluids.drag import Clift

        return float(Clift(min(reynolds, self.max_reynolds)))

    def validity(self, reynolds: float, body: Descriptors, density_ratio: float) -> str | None:
        """A note above the curve's range (Re > 10⁶)."""
        if reynolds > self.max_reynolds:
            return f"Re = {reynolds:.3g} is above the standard drag curve's range (1e6)"
        return None


#: The drag laws by name; the first is the default.
LAWS: dict[str, DragLaw] = {
    law.name: law for law in (BagheriBonadonna(), Ganser(), StandardSphere())
}
DEFAULT_LAW = BagheriBonadonna.name


def drag_law(name: str) -> DragLaw:
    """The law called ``name``.

    Raises
    ------
    ConfigError
        For an unknown name (the message lists the known ones).
    """
    try:
        return LAWS[name]
    except KeyError:
        raise ConfigError(f"unknown drag law {name!r}: known laws are {', '.join(LAWS)}") from None
