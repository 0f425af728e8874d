"""The target pressure-elongation curve (P in kPa, dL in mm).

The paper's target is its measured FAE law (section III, before eq. (5)),
``dL = -0.0161 P^2 + 2.1458 P + 1.1636``, evaluated by :mod:`model.law` with
``zero_offset = True``: the fit's 1.1636 mm at P = 0 is a fitting artefact (an un-pressurized
FAE does not lengthen), and an FEA curve starts at dL(0) = 0, so the offset is dropped.
For one FAU the target is a third of it: the three FAUs of an FAE share one pressure and, with
stiff plane connections, add their elongations (checked on the axisymmetric FAE, see
docs/calibration.md).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from model import law as model_law
from model.parameters import PressureLaw

#: The pressures (kPa) the paper target is compared at: the FEA's load steps of 5 kPa up to
#: 45 kPa, the top of the Fig. 19 range (P = 0 is dL = 0 on both sides and carries nothing).
PAPER_PRESSURES_KPA = tuple(float(p) for p in range(5, 46, 5))
#: Range the paper law is compared over (kPa).
PAPER_RANGE_KPA = (0.0, 45.0)


@dataclass(frozen=True)
class Target:
    """A target curve: ``elongation_mm`` at ``pressures_kpa`` (strictly increasing, >= 0).

    ``range_mm`` is what the RMS is expressed as a percentage of: for the paper law its rise
    over 0-45 kPa, for measured rows max - min of their elongations.
    """

    name: str
    pressures_kpa: NDArray[np.float64]
    elongation_mm: NDArray[np.float64]
    range_mm: float

    def __post_init__(self) -> None:
        p, e = self.pressures_kpa, self.elongation_mm
        if p.ndim != 1 or p.shape != e.shape or p.size < 2:
            raise ValueError(f"target {self.name!r}: need >= 2 (pressure, elongation) pairs")
        if not (np.all(np.isfinite(p)) and np.all(np.isfinite(e))):
            raise ValueError(f"target {self.name!r}: pressures and elongations must be finite")
        if np.any(p < 0) or np.any(np.diff(p) <= 0):
            raise ValueError(f"target {self.name!r}: pressures must be >= 0 and increasing")
        if not (math.isfinite(self.range_mm) and self.range_mm > 0):
            raise ValueError(f"target {self.name!r}: range_mm = {self.range_mm!r} must be > 0")


def paper_target(fraction: float = 1.0,
                 pressures_kpa: tuple[float, ...] = PAPER_PRESSURES_KPA) -> Target:
    """The paper's FAE law with zero offset, times ``fraction`` (1/3 for one FAU)."""
    if not (math.isfinite(fraction) and fraction > 0):
        raise ValueError(f"fraction = {fraction!r} is not allowed: must be > 0")
    law = PressureLaw()
    p = np.asarray(pressures_kpa, dtype=float)
    e = fraction * model_law.elongation_mm(law, p)
    lo, hi = fraction * model_law.elongation_mm(law, np.array(PAPER_RANGE_KPA))
    name = "paper law" if fraction == 1.0 else f"paper law x {fraction:.4g}"
    return Target(name, p, e, float(hi - lo))


def target_from_rows(rows: list[tuple[float, float]], name: str = "csv") -> Target:
    """A target from ``(pressure_kpa, elongation_mm)`` rows (sorted here; duplicates refused)."""
    if len(rows) < 2:
        raise ValueError(f"{len(rows)} rows is not allowed: need >= 2 (pressure_kpa, "
                         "elongation_mm) rows")
    data = np.array(sorted(rows), dtype=float)
    p, e = data[:, 0], data[:, 1]
    if np.any(np.diff(p) == 0):
        dup = p[1:][np.diff(p) == 0][0]
        raise ValueError(f"pressure_kpa = {dup:g} appears twice: one row per pressure")
    span = float(e.max() - e.min())
    return Target(name, p, e, span if span > 0 else float("nan"))
