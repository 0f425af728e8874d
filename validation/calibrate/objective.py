"""The calibration objective: an FEA curve against the target (mm, kPa).

The FEA curve is the converged load steps ``(P_k, dL_k)`` with ``(0, 0)`` in front. It is
interpolated linearly at the target pressures. Beyond the last converged pressure (a run that
stopped: a balloon limit, inverted elements) it is continued with the slope of its last
segment, so an early stop costs what its trend implies and the residual stays continuous for
the optimizer; such an evaluation is marked incomplete and is never reported as the optimum.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from validation.calibrate.target import Target


@dataclass(frozen=True)
class Score:
    """Residuals (FEA - target, mm) at the target pressures, their RMS (mm) and % of range."""

    residuals_mm: NDArray[np.float64]
    rms_mm: float
    rms_percent: float
    complete: bool  # the FEA reached the highest target pressure


def fea_at(pressures_kpa: ArrayLike, elongation_mm: ArrayLike,
           at_kpa: NDArray[np.float64]) -> tuple[NDArray[np.float64], bool]:
    """The FEA curve at ``at_kpa`` (see the module docstring) and whether it covers them."""
    p = np.concatenate([[0.0], np.asarray(pressures_kpa, dtype=float)])
    e = np.concatenate([[0.0], np.asarray(elongation_mm, dtype=float)])
    order = np.argsort(p, kind="stable")
    p, e = p[order], e[order]
    keep = np.concatenate([[True], np.diff(p) > 0])
    p, e = p[keep], e[keep]
    values = np.interp(at_kpa, p, e)
    beyond = at_kpa > p[-1] + 1e-9
    if np.any(beyond):
        slope = (e[-1] - e[-2]) / (p[-1] - p[-2]) if p.size >= 2 else 0.0
        values[beyond] = e[-1] + slope * (at_kpa[beyond] - p[-1])
    return values, not bool(np.any(beyond))


def score(pressures_kpa: ArrayLike, elongation_mm: ArrayLike, target: Target) -> Score:
    """RMS of the FEA curve against ``target``: ``sqrt(mean((FEA - target)^2))`` at the
    target's pressures, and that as a percentage of ``target.range_mm``."""
    values, complete = fea_at(pressures_kpa, elongation_mm, target.pressures_kpa)
    residuals = values - target.elongation_mm
    rms = math.sqrt(float(np.mean(residuals**2)))
    return Score(residuals, rms, 100.0 * rms / target.range_mm, complete)
