"""Thin-film force sensor calibration: least-squares polynomial of raw counts -> load (N).

Thin-film (FSR-type) sensors are nonlinear, so the degree is a choice (1 to 3); the fit
reports R^2 and the RMS residual so the operator sees whether the degree suffices.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

MAX_DEGREE = 3


@dataclass(frozen=True)
class ForceCalibration:
    """``load_n = sum(coefficients[i] * raw**i)``; fitted on raw counts in ``raw_range``."""

    coefficients: tuple[float, ...]
    r_squared: float
    rmse_n: float
    n_points: int
    raw_range: tuple[float, float]

    @property
    def degree(self) -> int:
        return len(self.coefficients) - 1

    def apply(self, raw: ArrayLike) -> NDArray[np.float64] | float:
        """Load in N for raw counts (scalar or array)."""
        out = np.polynomial.polynomial.polyval(np.asarray(raw, dtype=float), self.coefficients)
        return float(out) if np.ndim(out) == 0 else out

    def to_dict(self) -> dict:
        return {
            "coefficients": list(self.coefficients),
            "r_squared": self.r_squared,
            "rmse_n": self.rmse_n,
            "n_points": self.n_points,
            "raw_range": list(self.raw_range),
        }

    @classmethod
    def from_dict(cls, data: dict) -> ForceCalibration:
        keys = {"coefficients", "r_squared", "rmse_n", "n_points", "raw_range"}
        if set(data) != keys:
            raise ValueError(
                f"force calibration keys = {sorted(data)} is not allowed: {sorted(keys)}"
            )
        return cls(
            tuple(float(c) for c in data["coefficients"]),
            float(data["r_squared"]),
            float(data["rmse_n"]),
            int(data["n_points"]),
            (float(data["raw_range"][0]), float(data["raw_range"][1])),
        )


def fit_force_calibration(
    raw_counts: ArrayLike, loads_n: ArrayLike, degree: int = 2
) -> ForceCalibration:
    """Least-squares fit of known ``loads_n`` (N) against ``raw_counts`` (polynomial degree)."""
    if not 1 <= degree <= MAX_DEGREE:
        raise ValueError(f"degree = {degree} is not allowed: 1 to {MAX_DEGREE}")
    x = np.asarray(raw_counts, dtype=float).ravel()
    y = np.asarray(loads_n, dtype=float).ravel()
    if x.shape != y.shape:
        raise ValueError(f"raw_counts ({x.size}) and loads_n ({y.size}) must have equal length")
    if not (np.isfinite(x).all() and np.isfinite(y).all()):
        raise ValueError("raw_counts/loads_n contain non-finite values: not allowed")
    if np.unique(x).size < degree + 1:
        raise ValueError(
            f"distinct raw_counts = {np.unique(x).size} is not allowed: need >= {degree + 1}"
            f" for degree {degree}"
        )
    # polyfit scales the columns of its Vandermonde matrix, so counts up to 65535 are fine.
    coefficients = np.polynomial.polynomial.polyfit(x, y, degree)
    residual = y - np.polynomial.polynomial.polyval(x, coefficients)
    ss_res = float(residual @ residual)
    ss_tot = float(((y - y.mean()) ** 2).sum())
    r_squared = 1.0 - ss_res / ss_tot if ss_tot > 0 else float("nan")
    return ForceCalibration(
        tuple(float(c) for c in coefficients),
        r_squared,
        float(np.sqrt(ss_res / x.size)),
        int(x.size),
        (float(x.min()), float(x.max())),
    )
