"""Closed-end thick tube under internal pressure (Rivlin): incompressible Yeoh, uniform axial
stretch, the cap's load carried by the wall.

Undeformed radii A <= R <= B, deformed a <= r <= b, uniform axial stretch lambda_z.
Incompressibility: ``lambda_z (r^2 - a^2) = R^2 - A^2``; stretches
``lambda_theta = r / R``, ``lambda_r = 1 / (lambda_theta lambda_z)``, and
``I1 = lambda_r^2 + lambda_theta^2 + lambda_z^2``. With ``W1 = dW/dI1`` (``fea.closed_form``)
the Cauchy stresses are ``sigma_i = 2 W1 lambda_i^2 - q``.

Two equilibrium conditions fix (lambda_a = a / A, lambda_z) for a pressure p:

1. radial: ``p = integral_a^b 2 W1 (lambda_theta^2 - lambda_r^2) / r dr``
   (``d sigma_rr/dr = (sigma_tt - sigma_rr)/r``, ``sigma_rr(a) = -p``, ``sigma_rr(b) = 0``);
2. axial: the wall's force ``N = 2 pi integral_a^b sigma_zz r dr`` balances the pressure on
   the cap, ``N = p pi a^2``. Integrating ``sigma_rr`` by parts with (1),
   ``N = p pi a^2 + pi integral_a^b 2 W1 (2 lambda_z^2 - lambda_theta^2 - lambda_r^2) r dr``,
   so the condition is ``integral_a^b W1 (2 lambda_z^2 - lambda_theta^2 - lambda_r^2) r dr = 0``.

Small strain (nu = 1/2, Lame): the closed-end axial strain is zero to first order (it is
(1 - 2 nu) sigma_z / E) and ``dp/d lambda_a = 2 mu (1 - A^2/B^2)`` as in plane strain; the
tests check both limits. Units: mm, MPa.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from scipy.integrate import quad
from scipy.optimize import brentq

from fea.closed_form import YeohCoefficients, _check_radii

_QUAD_TOL = 1e-12


@dataclass(frozen=True)
class ClosedTube:
    """The deformed state of the closed-end tube at one pressure."""

    pressure_mpa: float
    inner_stretch: float  # lambda_a = a / A
    axial_stretch: float  # lambda_z
    inner_radius_mm: float  # a
    axial_force_n: float  # the wall's axial force N = p pi a^2


def _radius(R: float, A: float, lam_a: float, lam_z: float) -> float:
    return math.sqrt((lam_a * A) ** 2 + (R * R - A * A) / lam_z)


def _integrals(lam_a: float, lam_z: float, material: YeohCoefficients, A: float, B: float
               ) -> tuple[float, float]:
    """(radial: p, axial: integral W1 (2 lz^2 - lt^2 - lr^2) r dr), over the undeformed R
    (dr = R dR / (lambda_z r))."""

    def stretches(R: float) -> tuple[float, float, float]:
        r = _radius(R, A, lam_a, lam_z)
        lt = r / R
        lr = 1.0 / (lt * lam_z)
        return r, lt, lr

    def radial(R: float) -> float:
        r, lt, lr = stretches(R)
        w1 = material.w1(lr * lr + lt * lt + lam_z * lam_z)
        return 2.0 * w1 * (lt * lt - lr * lr) / r * R / (lam_z * r)

    def axial(R: float) -> float:
        r, lt, lr = stretches(R)
        w1 = material.w1(lr * lr + lt * lt + lam_z * lam_z)
        return w1 * (2.0 * lam_z * lam_z - lt * lt - lr * lr) * r * R / (lam_z * r)

    tiny = 1e-15 * abs(material.c10_mpa) * B
    p, _ = quad(radial, A, B, epsabs=tiny, epsrel=_QUAD_TOL, limit=200)
    s, _ = quad(axial, A, B, epsabs=tiny * B, epsrel=_QUAD_TOL, limit=200)
    return p, s


def axial_stretch(lam_a: float, material: YeohCoefficients, inner_radius_mm: float,
                  outer_radius_mm: float) -> float:
    """lambda_z of the closed-end tube at inner stretch lambda_a (the axial condition)."""
    _check_radii(inner_radius_mm, outer_radius_mm)

    def g(lz: float) -> float:
        return _integrals(lam_a, lz, material, inner_radius_mm, outer_radius_mm)[1]

    lo, hi = 0.5, 2.0
    while g(lo) > 0.0 and lo > 0.05:
        lo *= 0.5
    while g(hi) < 0.0 and hi < 50.0:
        hi *= 1.5
    return brentq(g, lo, hi, xtol=1e-15, rtol=1e-14, maxiter=200)


def closed_tube(pressure_mpa: float, material: YeohCoefficients, inner_radius_mm: float,
                outer_radius_mm: float, max_stretch: float = 10.0) -> ClosedTube:
    """The closed-end state at ``pressure_mpa`` > 0 (the first root above lambda_a = 1)."""
    _check_radii(inner_radius_mm, outer_radius_mm)
    if not (math.isfinite(pressure_mpa) and pressure_mpa > 0.0):
        raise ValueError(f"pressure_mpa = {pressure_mpa!r} is not allowed: must be > 0")
    A, B = inner_radius_mm, outer_radius_mm

    def f(lam_a: float) -> float:
        lz = axial_stretch(lam_a, material, A, B)
        return _integrals(lam_a, lz, material, A, B)[0] - pressure_mpa

    lo, hi = 1.0, 1.0 + 1e-3
    while f(hi) < 0.0:
        lo, hi = hi, hi * 1.25
        if hi > max_stretch:
            raise ValueError(
                f"pressure_mpa = {pressure_mpa!r} is not allowed: the tube does not reach it "
                f"for inner stretch <= {max_stretch}")
    lam_a = brentq(f, lo, hi, xtol=1e-14, rtol=1e-14, maxiter=200)
    lz = axial_stretch(lam_a, material, A, B)
    a = lam_a * A
    return ClosedTube(pressure_mpa, lam_a, lz, a, pressure_mpa * math.pi * a * a)


def pressure_at(lam_a: float, material: YeohCoefficients, inner_radius_mm: float,
                outer_radius_mm: float) -> float:
    """p (MPa) of the closed-end tube at inner stretch lambda_a."""
    lz = axial_stretch(lam_a, material, inner_radius_mm, outer_radius_mm)
    return _integrals(lam_a, lz, material, inner_radius_mm, outer_radius_mm)[0]
