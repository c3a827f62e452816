"""Closed forms for an ellipsoid of semi-axes a ≥ b ≥ c: the descriptors' exact values.

The principal extents of an ellipsoid are its axes (L, I, S) = (2a, 2b, 2c); its volume
is 4πabc/3 and its surface area follows Legendre's form with incomplete elliptic
integrals of the first and second kind,

    A = 2πc² + 2πab/sin φ · (E(φ, k)·sin²φ + F(φ, k)·cos²φ),
    cos φ = c/a,  k² = a²(b² − c²) / (b²(a² − c²)),

so the tests and the validation compare the mesh-based descriptors against exact numbers.
"""

from __future__ import annotations

import math

from scipy import special

from scarlet.settling.descriptors import Descriptors


def ellipsoid_surface_area(a: float, b: float, c: float) -> float:
    """Exact surface area of the ellipsoid with semi-axes ``a, b, c`` (any order)."""
    a, b, c = sorted((float(a), float(b), float(c)), reverse=True)
    if a - c <= 1e-12 * a:
        return 4.0 * math.pi * a * a
    phi = math.acos(c / a)
    m = a * a * (b * b - c * c) / (b * b * (a * a - c * c))
    sin_phi = math.sin(phi)
    elliptic = special.ellipeinc(phi, m) * sin_phi**2 + special.ellipkinc(phi, m) * (
        1.0 - sin_phi**2
    )
    return 2.0 * math.pi * c * c + 2.0 * math.pi * a * b / sin_phi * float(elliptic)


def ellipsoid_descriptors(a: float, b: float, c: float) -> Descriptors:
    """Exact descriptors of the ellipsoid with semi-axes ``a, b, c`` (any order)."""
    a, b, c = sorted((float(a), float(b), float(c)), reverse=True)
    volume = 4.0 / 3.0 * math.pi * a * b * c
    return Descriptors.of(2 * a, 2 * b, 2 * c, volume, ellipsoid_surface_area(a, b, c))
