"""Closed-form inflation of incompressible Yeoh thick-walled cylinders and spheres.

Derivation (our own; the paper, section V, only reports Abaqus runs). Undeformed radii
A <= R <= B, deformed a <= r <= b. Incompressibility fixes the deformed radius of every
material shell:

- plane-strain cylinder: ``r^2 - a^2 = R^2 - A^2``, stretches
  ``(lambda_r, lambda_theta, lambda_z) = (1/lambda, lambda, 1)`` with ``lambda = r / R``,
  so ``I1 = lambda^2 + lambda^-2 + 1``;
- sphere: ``r^3 - a^3 = R^3 - A^3``, stretches ``(lambda^-2, lambda, lambda)``, so
  ``I1 = 2 lambda^2 + lambda^-4``.

With the Yeoh energy ``W = C10 (I1-3) + C20 (I1-3)^2 + C30 (I1-3)^3`` and
``W1 = dW/dI1 = C10 + 2 C20 (I1-3) + 3 C30 (I1-3)^2`` the principal Cauchy stresses are
``sigma_i = 2 W1 lambda_i^2 - q``, hence the stress differences

- cylinder: ``sigma_tt - sigma_rr = 2 W1 (lambda^2 - lambda^-2)``,
- sphere:   ``sigma_tt - sigma_rr = 2 W1 (lambda^2 - lambda^-4)``.

Radial equilibrium ``d sigma_rr / dr = k (sigma_tt - sigma_rr) / r`` (k = 1 cylinder,
k = 2 sphere) with ``sigma_rr(a) = -p`` and ``sigma_rr(b) = 0`` gives the inner pressure

    p = k * integral_a^b (sigma_tt - sigma_rr)(r) / r dr,

evaluated with ``scipy.integrate.quad`` (relative tolerance 1e-12) and inverted for the
inner stretch ``lambda_a = a / A`` with ``brentq``.

Small-strain limits (shear modulus mu = 2 C10), which the tests check against Lamé's
solutions at nu = 1/2:

- cylinder: ``p = 2 mu (lambda_a - 1) (1 - A^2/B^2)``,
- sphere:   ``p = 4 mu (lambda_a - 1) (1 - A^3/B^3)``.

Units: mm and MPa (any consistent set works: the formulas are scale-free in length).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

from scipy.integrate import quad
from scipy.optimize import brentq

Shape = Literal["cylinder", "sphere"]

_QUAD_TOL = 1e-12


@dataclass(frozen=True)
class YeohCoefficients:
    """Incompressible Yeoh coefficients (MPa)."""

    c10_mpa: float
    c20_mpa: float = 0.0
    c30_mpa: float = 0.0

    def w1(self, i1: float) -> float:
        """dW/dI1 (MPa) at the first invariant ``i1``."""
        x = i1 - 3.0
        return self.c10_mpa + 2.0 * self.c20_mpa * x + 3.0 * self.c30_mpa * x * x


def _check_radii(inner_radius_mm: float, outer_radius_mm: float) -> None:
    if not (math.isfinite(inner_radius_mm) and inner_radius_mm > 0.0):
        raise ValueError(
            f"inner_radius_mm = {inner_radius_mm!r} is not allowed: must be a finite number > 0"
        )
    if not (math.isfinite(outer_radius_mm) and outer_radius_mm > inner_radius_mm):
        raise ValueError(
            f"outer_radius_mm = {outer_radius_mm!r} is not allowed: must be > inner_radius_mm "
            f"= {inner_radius_mm!r}"
        )


def _exponent(shape: Shape) -> int:
    if shape == "cylinder":
        return 2
    if shape == "sphere":
        return 3
    raise ValueError(f"shape = {shape!r} is not allowed: must be 'cylinder' or 'sphere'")


def stress_difference(shape: Shape, stretch: float, material: YeohCoefficients) -> float:
    """sigma_tt - sigma_rr (MPa) at hoop stretch ``stretch`` (see the module docstring)."""
    lam2 = stretch * stretch
    if shape == "cylinder":
        i1 = lam2 + 1.0 / lam2 + 1.0
        return 2.0 * material.w1(i1) * (lam2 - 1.0 / lam2)
    i1 = 2.0 * lam2 + 1.0 / (lam2 * lam2)
    return 2.0 * material.w1(i1) * (lam2 - 1.0 / (lam2 * lam2))


def deformed_radius(
    shape: Shape, undeformed_radius_mm: float, inner_radius_mm: float, inner_stretch: float
) -> float:
    """Deformed radius r (mm) of the shell at undeformed radius R, from incompressibility."""
    n = _exponent(shape)
    c = (inner_stretch * inner_radius_mm) ** n - inner_radius_mm**n
    return (undeformed_radius_mm**n + c) ** (1.0 / n)


def inner_pressure(
    shape: Shape,
    inner_stretch: float,
    material: YeohCoefficients,
    inner_radius_mm: float,
    outer_radius_mm: float,
) -> float:
    """Inner pressure p (MPa) that inflates the wall to inner stretch ``a / A``."""
    _check_radii(inner_radius_mm, outer_radius_mm)
    if not (math.isfinite(inner_stretch) and inner_stretch > 0.0):
        raise ValueError(f"inner_stretch = {inner_stretch!r} is not allowed: must be > 0")
    n = _exponent(shape)
    k = n - 1
    A = inner_radius_mm
    c = (inner_stretch * A) ** n - A**n
    a = inner_stretch * A
    b = (outer_radius_mm**n + c) ** (1.0 / n)

    def integrand(r: float) -> float:
        R = (r**n - c) ** (1.0 / n)
        return stress_difference(shape, r / R, material) / r

    # epsabs: 1e-15 of the modulus scale, so near-zero pressures (lambda_a ~ 1) converge too
    tiny = 1e-15 * abs(material.c10_mpa)
    value, _ = quad(integrand, a, b, epsabs=tiny, epsrel=_QUAD_TOL, limit=200)
    return k * value


def inner_stretch(
    shape: Shape,
    pressure_mpa: float,
    material: YeohCoefficients,
    inner_radius_mm: float,
    outer_radius_mm: float,
    max_stretch: float = 20.0,
) -> float:
    """Inner stretch a / A reached at inner pressure ``pressure_mpa`` (MPa), by brentq.

    Returns the FIRST root above 1 (below 1 for p < 0): the branch a pressure-controlled
    inflation follows. Spheres have a pressure maximum (neo-Hooke always; the example Yeoh
    sphere C10 = 0.011, C20 = 0.0002 MPa, B/A = 2 at lambda_a ~ 2, 19.06 kPa), beyond which
    the same pressure is reached again at a larger stretch. Raises ``ValueError`` when the
    pressure exceeds what the wall carries up to ``max_stretch``.
    """
    if not math.isfinite(pressure_mpa):
        raise ValueError(f"pressure_mpa = {pressure_mpa!r} is not allowed: must be finite")
    if pressure_mpa == 0.0:
        return 1.0

    def f(lam: float) -> float:
        return inner_pressure(shape, lam, material, inner_radius_mm, outer_radius_mm) - pressure_mpa

    if pressure_mpa > 0.0:
        lo, hi = 1.0, 1.0 + 1e-3
        while f(hi) < 0.0:
            lo, hi = hi, min(hi * 1.25, max_stretch)
            if lo >= max_stretch:
                raise ValueError(
                    f"pressure_mpa = {pressure_mpa!r} is not allowed: the wall does not reach "
                    f"it for inner stretch <= {max_stretch}"
                )
    else:
        lo, hi = 0.5, 1.0
        if f(lo) > 0.0:
            raise ValueError(
                f"pressure_mpa = {pressure_mpa!r} is not allowed: compresses the cavity below "
                "half its radius"
            )
    return brentq(f, lo, hi, xtol=1e-15, rtol=1e-15, maxiter=200)


def lame_small_strain_slope(
    shape: Shape, shear_modulus_mpa: float, inner_radius_mm: float, outer_radius_mm: float
) -> float:
    """dp / d(lambda_a) (MPa) at the undeformed state for an incompressible linear solid.

    Cylinder (plane strain): ``2 mu (1 - A^2/B^2)``; sphere: ``4 mu (1 - A^3/B^3)``.
    """
    _check_radii(inner_radius_mm, outer_radius_mm)
    ratio = inner_radius_mm / outer_radius_mm
    if _exponent(shape) == 2:
        return 2.0 * shear_modulus_mpa * (1.0 - ratio**2)
    return 4.0 * shear_modulus_mpa * (1.0 - ratio**3)
