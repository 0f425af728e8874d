"""Pressure-elongation law of one FAE: evaluate, invert, fit (section III, before eq. (5)).

The law is a :class:`model.parameters.PressureLaw`: ``dL(P) = sum_k c_k P^k`` with P in kPa
and dL in mm, valid on ``[min_pressure_kpa, max_pressure_kpa]``: the published coefficients
are data in the paper's units. The core API takes MPa (:func:`elongation`, :func:`pressure`,
:func:`check_pressures_mpa`); the ``*_kpa`` functions are the same law named in the lab's unit,
for callers that speak kPa (the rig simulator, the tests against the paper's numbers).

With ``zero_offset`` the constant ``c_0`` is dropped (so ``dL(0) = 0``: a group at 0 kPa
keeps its rest length); the paper's fit has ``c_0 = 1.1636 mm``, which would otherwise lengthen
every un-pressurized FAE.

Inversion: degree 1 and 2 laws use the closed form (for the quadratic the cancellation-free
root ``P = 2 y / (c1 + sqrt(c1^2 + 4 c2 y))``); higher degrees a safeguarded Newton
iteration inside the range, where the law is monotonic (checked by ``PressureLaw``). Near
the end of the paper's range the law is flat (``dL'(66.64 kPa) = 0``), so there a round-off
change of dL moves P by ``sqrt(dL round-off / 0.0161)``: pressures round-trip to 1e-9 kPa
only below about 66 kPa.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.polynomial import polynomial as npoly
from numpy.typing import ArrayLike, NDArray

from model import _checks
from model.parameters import KPA_PER_MPA, PressureLaw, first_maximum_kpa

#: Elongations within this distance (mm) outside the law's range are round-off: they map
#: to the range end instead of being reported infeasible (1e-9 mm is far below any tolerance
#: of a cast silicone part and far above double round-off on lengths of ~100 mm).
ROUNDOFF_MM = 1e-9


def effective_coefficients(law: PressureLaw) -> tuple[float, ...]:
    """Coefficients (c0, c1, ...) actually used: c0 = 0 when ``zero_offset`` is set."""
    coeffs = law.coefficients_mm
    return (0.0, *coeffs[1:]) if law.zero_offset else coeffs


def _horner(coeffs: tuple[float, ...], x: NDArray[np.float64]) -> NDArray[np.float64]:
    result = np.full_like(x, coeffs[-1])
    for c in coeffs[-2::-1]:
        result = result * x + c
    return result


def elongation_unchecked(
    law: PressureLaw, pressure_kpa: NDArray[np.float64]
) -> NDArray[np.float64]:
    """dL(P) in mm without range checks (for callers that checked already)."""
    return _horner(effective_coefficients(law), pressure_kpa)


def elongation_range_mm(law: PressureLaw) -> tuple[float, float]:
    """(dL(min_pressure_kpa), dL(max_pressure_kpa)) in mm."""
    ends = elongation_unchecked(law, np.array([law.min_pressure_kpa, law.max_pressure_kpa]))
    return float(ends[0]), float(ends[1])


def check_pressures(name: str, pressure_kpa: ArrayLike, law: PressureLaw) -> NDArray[np.float64]:
    """Pressures as an array, each inside the law's valid range (else ``ValueError``)."""
    lo, hi = law.min_pressure_kpa, law.max_pressure_kpa
    array = _checks.as_float_array(name, pressure_kpa)
    bad = (array < lo) | (array > hi)
    if bad.any():
        raise ValueError(
            f"{name} = {float(array[bad].flat[0]):g} kPa is not allowed: must be in "
            f"[{lo:g}, {hi:.2f}] kPa, the pressure law's valid range"
        )
    return array


def check_pressures_mpa(
    name: str, pressure_mpa: ArrayLike, law: PressureLaw
) -> NDArray[np.float64]:
    """Pressures (MPa) as an array, each inside the law's valid range (else ``ValueError``)."""
    array = _checks.as_float_array(name, pressure_mpa)
    lo, hi = law.min_pressure_mpa, law.max_pressure_mpa
    bad = (array < lo) | (array > hi)
    if bad.any():
        raise ValueError(
            f"{name} = {float(array[bad].flat[0]):g} MPa is not allowed: must be in "
            f"[{lo:g}, {hi:.5f}] MPa, the pressure law's valid range"
        )
    return array


def elongation(law: PressureLaw, pressure_mpa: ArrayLike) -> NDArray[np.float64]:
    """Elongation dL (mm) of one FAE at pressure P (MPa), P inside the law's range."""
    p = check_pressures_mpa("pressure_mpa", pressure_mpa, law)
    return elongation_unchecked(law, p * KPA_PER_MPA)


def pressure(law: PressureLaw, elongation_mm: ArrayLike) -> NDArray[np.float64]:
    """P (MPa) giving elongation dL (mm); ``ValueError`` outside the law's range."""
    return pressure_kpa(law, elongation_mm) / KPA_PER_MPA


def elongation_mm(law: PressureLaw, pressure_kpa: ArrayLike) -> NDArray[np.float64]:
    """Elongation dL (mm) of one FAE at pressure P (kPa), P inside the law's range."""
    return elongation_unchecked(law, check_pressures("pressure_kpa", pressure_kpa, law))


def _invert_in_range(
    law: PressureLaw, y: NDArray[np.float64]
) -> NDArray[np.float64]:
    """P with dL(P) = y for y inside the elongation range (unchecked)."""
    coeffs = effective_coefficients(law)
    c0, c1 = coeffs[0], coeffs[1]
    if len(coeffs) == 2:
        return (y - c0) / c1
    if len(coeffs) == 3 and c1 > 0.0:
        c2 = coeffs[2]
        shifted = y - c0
        disc = np.maximum(c1 * c1 + 4.0 * c2 * shifted, 0.0)  # >= 0 up to round-off in range
        return 2.0 * shifted / (c1 + np.sqrt(disc))
    return _newton_in_range(law, coeffs, y)


def _newton_in_range(
    law: PressureLaw, coeffs: tuple[float, ...], y: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Newton's method kept inside a shrinking bracket (bisection where Newton leaves it)."""
    derivative = tuple(npoly.polyder(coeffs))
    lo = np.full_like(y, law.min_pressure_kpa)
    hi = np.full_like(y, law.max_pressure_kpa)
    y_lo, y_hi = elongation_range_mm(law)
    x = lo + (hi - lo) * np.clip((y - y_lo) / (y_hi - y_lo), 0.0, 1.0)
    for _ in range(200):
        f = _horner(coeffs, x) - y
        lo = np.where(f < 0.0, x, lo)
        hi = np.where(f >= 0.0, x, hi)
        slope = _horner(derivative, x)
        with np.errstate(divide="ignore", invalid="ignore"):
            step = x - f / slope
        outside = ~((step > lo) & (step < hi)) | ~(slope > 0.0)
        new = np.where(outside, 0.5 * (lo + hi), step)
        done = np.abs(new - x) <= 1e-14 * (1.0 + np.abs(x))
        x = new
        if done.all():
            break
    return x


@dataclass(frozen=True)
class Inversion:
    """Result of :func:`invert`: pressures (NaN outside the range) and where/why not."""

    pressure_kpa: NDArray[np.float64]
    below: NDArray[np.bool_]
    above: NDArray[np.bool_]

    @property
    def pressure_mpa(self) -> NDArray[np.float64]:
        """The pressures in MPa."""
        return self.pressure_kpa / KPA_PER_MPA


def invert(law: PressureLaw, elongation_mm: ArrayLike) -> Inversion:
    """P(dL) in kPa for any elongations; NaN and a flag where dL leaves the law's range.

    Never clamps: values beyond the range by more than :data:`ROUNDOFF_MM` are flagged.
    """
    y = _checks.as_float_array("elongation_mm", elongation_mm)
    y_lo, y_hi = elongation_range_mm(law)
    below = y < y_lo - ROUNDOFF_MM
    above = y > y_hi + ROUNDOFF_MM
    inside = np.clip(y, y_lo, y_hi)  # moves only round-off-sized excursions (see above)
    pressure = _invert_in_range(law, inside)
    pressure = np.where(below | above, np.nan, pressure)
    return Inversion(pressure, below, above)


def pressure_kpa(law: PressureLaw, elongation_mm: ArrayLike) -> NDArray[np.float64]:
    """P (kPa) giving elongation dL (mm); ``ValueError`` outside the law's range."""
    result = invert(law, elongation_mm)
    bad = result.below | result.above
    if bad.any():
        y_lo, y_hi = elongation_range_mm(law)
        value = float(np.asarray(elongation_mm, dtype=float)[bad].flat[0])
        raise ValueError(
            f"elongation_mm = {value:g} is not allowed: must be in [{y_lo:g}, {y_hi:.4g}] mm, "
            f"the law's range for [{law.min_pressure_kpa:g}, {law.max_pressure_kpa:.2f}] kPa"
        )
    return result.pressure_kpa


def extended_pressure_kpa(law: PressureLaw, elongation_mm: float) -> float | None:
    """The polynomial's increasing-branch root for dL outside the range (for reasons only).

    Returns the real root nearest the valid range at which dL is increasing, or None when
    the polynomial never reaches ``elongation_mm`` there (e.g. above the parabola's top).
    """
    coeffs = list(effective_coefficients(law))
    coeffs[0] -= float(elongation_mm)
    if not all(np.isfinite(coeffs)):
        return None
    derivative = npoly.polyder(effective_coefficients(law))
    # A huge target (1e308 mm) overflows the companion matrix: no root worth reporting then.
    with np.errstate(all="ignore"):
        try:
            candidates = np.atleast_1d(npoly.polyroots(coeffs))
        except np.linalg.LinAlgError:
            return None
    roots = [
        r.real
        for r in candidates
        if np.isfinite(r) and abs(r.imag) < 1e-9 and npoly.polyval(r.real, derivative) > 0.0
    ]
    if not roots:
        return None
    mid = 0.5 * (law.min_pressure_kpa + law.max_pressure_kpa)
    return float(min(roots, key=lambda r: abs(r - mid)))


@dataclass(frozen=True)
class LawFit:
    """A fitted law with its goodness of fit.

    law: the fitted :class:`PressureLaw`, valid on the data's pressure span (and below the
        first maximum of the polynomial).
    r_squared: coefficient of determination of the fit on the data.
    residuals_mm: data minus fit, per point (mm), with the fit's own c0 (not zero-offset).
    rms_mm: root-mean-square residual (mm).
    """

    law: PressureLaw
    r_squared: float
    residuals_mm: NDArray[np.float64]
    rms_mm: float


def fit_law(
    pressure_kpa: ArrayLike, elongation_mm: ArrayLike, degree: int = 2, zero_offset: bool = True
) -> LawFit:
    """Least-squares polynomial ``dL(P)`` of ``degree`` through (P, dL) data.

    FEA or rig data can replace the paper's fit this way. The valid range is the data's
    pressure span, cut at the polynomial's first maximum if it has one inside.
    """
    if not (isinstance(degree, int) and 1 <= degree <= 6):
        raise ValueError(f"degree = {degree!r} is not allowed: integer in [1, 6]")
    p = _checks.nonnegative("pressure_kpa", pressure_kpa).ravel()
    y = _checks.as_float_array("elongation_mm", elongation_mm).ravel()
    if p.shape != y.shape:
        raise ValueError(
            f"pressure_kpa has {p.size} values, elongation_mm {y.size}: need equal counts"
        )
    if np.unique(p).size < degree + 1:
        raise ValueError(
            f"pressure_kpa has {np.unique(p).size} distinct values: a degree-{degree} fit "
            f"needs at least {degree + 1}"
        )
    coeffs = npoly.polyfit(p, y, degree)
    fitted = npoly.polyval(p, coeffs)
    residuals = y - fitted
    ss_tot = float(np.sum((y - y.mean()) ** 2))
    ss_res = float(np.sum(residuals**2))
    r_squared = 1.0 - ss_res / ss_tot if ss_tot > 0.0 else (1.0 if ss_res == 0.0 else 0.0)
    lo, hi = float(p.min()), float(p.max())
    peak = first_maximum_kpa(tuple(coeffs))
    hi = hi if peak is None or peak < lo else min(hi, peak)
    law = PressureLaw(tuple(float(c) for c in coeffs), lo, hi, zero_offset)
    rms = math.sqrt(ss_res / p.size)
    return LawFit(law, r_squared, residuals, rms)
