"""Robot parameters: one validated, immutable object shared by ``model`` and ``geometry``.

The paper's text gives no prototype dimensions (its figures are lost). The defaults below are
assumptions, chosen so that the paper's own claim holds in the model: one group inflated to
about 40 kPa bends the platform to about 60 degrees.

Derivation of the default radius. With eqs. (1)-(3), ``L_i = L - R*alpha*cos(theta + phi_i)``,
so ``sum_{i<j} (L_i - L_j)^2 = (9/2) R^2 alpha^2``. One group elongated by ``dL`` relative
to the other two gives ``2 dL^2`` on the left, hence ``alpha = 2 dL / (3 R)``. The paper's law
(Section III, after eq. (4)) gives ``dL(40) - dL(0) = 60.07 mm``; the constant term cancels in
the difference because the un-inflated groups carry it too. ``alpha = 60 deg`` then needs
``R = 2 * 60.07 / (3 * pi/3) = 38.2 mm``; we take ``R = 38 mm`` (60.4 deg at 40 kPa).
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, field

import numpy as np

#: The law's published coefficients are per kPa (the paper's unit); the core works in MPa.
KPA_PER_MPA = 1000.0


def first_maximum_kpa(coefficients_mm: tuple[float, ...]) -> float | None:
    """First P > 0 (kPa) where ``dL'(P) = 0`` changes sign from + to -, or None."""
    derivative = np.polynomial.polynomial.polyder(coefficients_mm)
    if len(derivative) < 2:
        return None
    second = np.polynomial.polynomial.polyder(derivative)
    roots = np.atleast_1d(np.polynomial.polynomial.polyroots(derivative))
    maxima = sorted(
        r.real
        for r in roots
        if abs(r.imag) < 1e-12
        and r.real > 0
        and np.polynomial.polynomial.polyval(r.real, second) < 0
    )
    return float(maxima[0]) if maxima else None


def _require_finite_positive(name: str, value: float) -> None:
    # bool is an int subclass: True would pass as 1 mm without the explicit exclusion.
    if isinstance(value, bool) or not (
        isinstance(value, numbers.Real) and math.isfinite(value) and value > 0
    ):
        raise ValueError(f"{name} = {value!r} is not allowed: must be a finite number > 0")


def _as_float(name: str, value: object) -> float:
    """``float(value)`` for a real number (not bool, not str), else ``ValueError`` naming it."""
    if isinstance(value, bool | str | bytes) or not isinstance(value, numbers.Real):
        raise ValueError(f"{name} = {value!r} is not allowed: must be a real number")
    return float(value)


def max_fae_diameter_mm(radius_mm: float) -> float:
    """Largest D (mm) for which neighbouring FAEs on the circle of radius R don't overlap.

    The centres of two neighbouring FAEs are ``sqrt(3) R`` apart (120 deg on the circle).
    """
    return math.sqrt(3.0) * radius_mm


@dataclass(frozen=True)
class PressureLaw:
    """Pressure-elongation law of one FAE: ``dL(P) = sum_k c_k P^k`` (P in kPa, dL in mm).

    The coefficients and range are data in the published units (mm, kPa), kept as printed so
    they can be compared with the paper; the functions of :mod:`model.law` and
    :mod:`model.chain` take pressures in MPa and convert with :data:`KPA_PER_MPA`.

    Default: the paper's empirical fit (section III, between eqs. (4) and (5)),
    ``dL = -0.0161 P^2 + 2.1458 P + 1.1636``, with the elongation of the whole FAE (the
    index ``i`` of the paper's law is the group, all FAUs of a group share one pressure).

    ``coefficients_mm`` holds ``(c0, c1, c2, ...)`` in ascending powers of P.
    The valid range is ``[min_pressure_kpa, max_pressure_kpa]``; by default it ends at the
    law's maximum, ``P* = -c1 / (2 c2) = 66.64 kPa``, beyond which the fit would predict a
    shortening under rising pressure. ``zero_offset`` decides how the fit's nonzero value at
    P = 0 (1.1636 mm) is used: ``True`` (default) subtracts it, so ``dL(0) = 0`` and the
    rest length is the un-pressurized length. Attitudes depend only on length differences,
    where the offset cancels either way.
    """

    coefficients_mm: tuple[float, ...] = (1.1636, 2.1458, -0.0161)
    min_pressure_kpa: float = 0.0
    max_pressure_kpa: float | None = None
    zero_offset: bool = True

    def __post_init__(self) -> None:
        raw = self.coefficients_mm
        if isinstance(raw, str | bytes) or not isinstance(raw, tuple | list | np.ndarray):
            raise ValueError(
                f"coefficients_mm = {raw!r} is not allowed: need a sequence of at least 2 "
                "finite numbers (c0, c1, ...)"
            )
        coeffs = tuple(_as_float(f"coefficients_mm[{k}]", c) for k, c in enumerate(raw))
        if len(coeffs) < 2 or not all(math.isfinite(c) for c in coeffs):
            raise ValueError(
                f"coefficients_mm = {self.coefficients_mm!r} is not allowed: "
                "need at least 2 finite coefficients (c0, c1, ...)"
            )
        object.__setattr__(self, "coefficients_mm", coeffs)
        if not isinstance(self.zero_offset, bool | np.bool_):
            raise ValueError(
                f"zero_offset = {self.zero_offset!r} is not allowed: must be True or False"
            )
        object.__setattr__(self, "zero_offset", bool(self.zero_offset))
        lo = _as_float("min_pressure_kpa", self.min_pressure_kpa)
        if self.max_pressure_kpa is None:
            object.__setattr__(self, "max_pressure_kpa", self._default_max())
        hi = _as_float("max_pressure_kpa", self.max_pressure_kpa)
        object.__setattr__(self, "min_pressure_kpa", lo)
        object.__setattr__(self, "max_pressure_kpa", hi)
        if not (math.isfinite(lo) and math.isfinite(hi) and 0.0 <= lo < hi):
            raise ValueError(
                f"pressure range [{lo}, {hi}] kPa is not allowed: need 0 <= min < max, finite"
            )
        derivative = np.polynomial.polynomial.polyder(coeffs)
        grid = np.linspace(lo, hi, 257)
        if np.any(np.polynomial.polynomial.polyval(grid, derivative) < -1e-12):
            raise ValueError(
                f"coefficients_mm = {coeffs} are not monotonic increasing on "
                f"[{lo}, {hi}] kPa: the law must be invertible on its valid range"
            )

    @property
    def min_pressure_mpa(self) -> float:
        """Lower end of the valid range in MPa (the core's unit)."""
        return self.min_pressure_kpa / KPA_PER_MPA

    @property
    def max_pressure_mpa(self) -> float:
        """Upper end of the valid range in MPa (the core's unit)."""
        return self.max_pressure_kpa / KPA_PER_MPA

    def _default_max(self) -> float:
        """End of the valid range: the law's first maximum on P > 0, else 100 kPa."""
        peak = first_maximum_kpa(self.coefficients_mm)
        return 100.0 if peak is None else peak


@dataclass(frozen=True)
class RobotParameters:
    """Geometry and actuation of the parallel soft robot (assumed defaults, see module doc).

    Attributes:
        radius_mm: R, radius of the circle carrying the FAE centres on both platforms (mm).
        fae_rest_length_mm: central length of one FAE at P = 0 (mm); three FAUs of 25 mm.
        faus_per_fae: number of independently pressurized FAUs (layers) per FAE.
        fae_diameter_mm: D, the FAE's (cavity) diameter used by the statics, eqs. (10)-(26) (mm).
        law: pressure-elongation law of one FAE.
    """

    radius_mm: float = 38.0
    fae_rest_length_mm: float = 75.0
    faus_per_fae: int = 3
    fae_diameter_mm: float = 30.0
    law: PressureLaw = field(default_factory=PressureLaw)

    def __post_init__(self) -> None:
        _require_finite_positive("radius_mm", self.radius_mm)
        _require_finite_positive("fae_rest_length_mm", self.fae_rest_length_mm)
        _require_finite_positive("fae_diameter_mm", self.fae_diameter_mm)
        faus = self.faus_per_fae
        if isinstance(faus, bool) or not (isinstance(faus, numbers.Integral) and 1 <= faus <= 20):
            raise ValueError(f"faus_per_fae = {faus!r} is not allowed: integer in [1, 20]")
        object.__setattr__(self, "faus_per_fae", int(faus))
        if not isinstance(self.law, PressureLaw):
            raise ValueError(
                f"law = {self.law!r} is not allowed: must be a PressureLaw "
                "(e.g. model.law.fit_law(...).law)"
            )
        if self.fae_diameter_mm >= max_fae_diameter_mm(self.radius_mm):
            raise ValueError(
                f"fae_diameter_mm = {self.fae_diameter_mm} with radius_mm = {self.radius_mm}: "
                f"neighbouring FAEs would overlap; need fae_diameter_mm < sqrt(3)*radius_mm "
                f"= {max_fae_diameter_mm(self.radius_mm):.3f}"
            )


DEFAULT_PARAMETERS = RobotParameters()
