"""Exact creeping-flow drag of spheroids: the Stokes-regime reference of the ``settling`` family.

A spheroid translating slowly through a viscous fluid has the resistance K (force per
velocity) of Oberbeck (1876), in the form of Happel & Brenner (1965, *Low Reynolds
number hydrodynamics*, §4-26). For a prolate spheroid of semi-axes a > b = c
(eccentricity e = √(1 − b²/a²), ℓ = ln((1 + e)/(1 − e))), moving along its axis and
across it:

    K_∥ = 16πμ·a·e³ / ((1 + e²)·ℓ − 2e),    K_⊥ = 32πμ·a·e³ / (2e + (3e² − 1)·ℓ);

for an oblate spheroid of semi-axes a = b > c (e = √(1 − c²/a²), α = arcsin e):

    K_∥ = 8πμ·a·e³ / (e·√(1 − e²) − (1 − 2e²)·α),
    K_⊥ = 16πμ·a·e³ / ((1 + 2e²)·α − e·√(1 − e²)).

Both tend to 6πμa for a sphere, and the oblate ones to 16μa and 32μa/3 for a disc.
A spheroid keeps its orientation as it falls in creeping flow (no torque), and its
velocity is K⁻¹·F; averaged over uniformly random orientations the vertical velocity is
F·(1/K_∥ + 2/K_⊥)/3, so relative to the volume-equivalent sphere (K = 3πμ·d_eq) it is
π·μ·d_eq·(1/K_∥ + 2/K_⊥) — the number the drag laws' Stokes shape factors estimate
(1/k_S of Bagheri & Bonadonna, K₁ of Ganser).
"""

from __future__ import annotations

import math


def spheroid_resistances(
    axial: float, equatorial: float, viscosity: float = 1.0
) -> tuple[float, float]:
    """K_∥ and K_⊥ of the spheroid of semi-axes ``axial`` (symmetry axis) and ``equatorial``."""
    if math.isclose(axial, equatorial, rel_tol=1e-9):
        sphere = 6.0 * math.pi * viscosity * axial
        return sphere, sphere
    mu = viscosity
    if axial > equatorial:  # prolate
        a = axial
        e = math.sqrt(1.0 - (equatorial / a) ** 2)
        ell = math.log((1.0 + e) / (1.0 - e))
        along = 16.0 * math.pi * mu * a * e**3 / ((1.0 + e * e) * ell - 2.0 * e)
        across = 32.0 * math.pi * mu * a * e**3 / (2.0 * e + (3.0 * e * e - 1.0) * ell)
        return along, across
    a = equatorial
    e = math.sqrt(1.0 - (axial / a) ** 2)
    alpha, root = math.asin(e), math.sqrt(1.0 - e * e)
    along = 8.0 * math.pi * mu * a * e**3 / (e * root - (1.0 - 2.0 * e * e) * alpha)
    across = 16.0 * math.pi * mu * a * e**3 / ((1.0 + 2.0 * e * e) * alpha - e * root)
    return along, across


def random_orientation_velocity_ratio(axial: float, equatorial: float) -> float:
    """Mean Stokes velocity of the randomly oriented spheroid over its equivalent sphere's.

    The ratio is π·μ·d_eq·(1/K_∥ + 2/K_⊥), d_eq the diameter of the sphere of the same
    volume.
    """
    along, across = spheroid_resistances(axial, equatorial)
    diameter = 2.0 * (axial * equatorial * equatorial) ** (1.0 / 3.0)
    return math.pi * diameter * (1.0 / along + 2.0 / across)
