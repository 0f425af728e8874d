"""Seed sweep + bounded ``scipy.optimize`` search of the free parameters.

The search runs in unit coordinates ``u in [0, 1]^k`` (a factor such as the stiffness scale
on a log scale), so one finite-difference step size suits every parameter.

* Seed: the base case itself (the uncalibrated default, also plotted) and a small scrambled
  Latin hypercube (``scipy.stats.qmc``, explicit seed) over the bounds, each point evaluated
  in-process through the sweep's point pipeline. The best seed starts the search.
* Search: ``least_squares`` (trust-region reflective, bounds, the residual vector at the
  target pressures; default) or ``minimize`` with ``Nelder-Mead``/``Powell`` and bounds on
  the RMS. The FEA is remeshed at every geometry change, so its curve carries mesh noise of
  order 0.1 % of the range: finite differences use a step of 5 % of each parameter's range.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from scipy import optimize
from scipy.stats import qmc

from validation.calibrate.evaluate import BudgetExhaustedError, Evaluation, Evaluator
from validation.calibrate.parameters import FreeParameter

Method = Literal["least_squares", "nelder-mead", "powell"]
METHODS = ("least_squares", "nelder-mead", "powell")


@dataclass
class CalibrationResult:
    """The default, the seeds, the optimum, and how the search ended."""

    default: Evaluation
    best: Evaluation | None
    evaluations: list[Evaluation]
    message: str


def _params(free: list[FreeParameter], u: np.ndarray) -> dict[str, float]:
    return {p.key: p.from_unit(float(x)) for p, x in zip(free, u, strict=True)}


def calibrate(evaluator: Evaluator, free: list[FreeParameter], *, seed_points: int = 4,
              method: Method = "least_squares", seed: int = 0,
              start: dict[str, float] | None = None) -> CalibrationResult:
    """Fit ``free`` so the FEA curve matches ``evaluator.target`` (see the module docstring).

    Args:
        evaluator: scores parameter sets (holds the base case, target, log and budget).
        free: the fitted parameters.
        seed_points: Latin-hypercube seeds besides the default (0: start from the default,
            or from ``start``).
        method: ``least_squares`` | ``nelder-mead`` | ``powell``.
        seed: the Latin hypercube's random seed.
        start: extra starting values (a known good point), evaluated as a seed.
    """
    if method not in METHODS:
        raise ValueError(f"method = {method!r} is not allowed: one of {', '.join(METHODS)}")
    if not (isinstance(seed_points, int) and 0 <= seed_points <= 64):
        raise ValueError(f"seed_points = {seed_points!r} is not allowed: integer in [0, 64]")
    default = evaluator({}, stage="default")
    seeds: list[tuple[np.ndarray, Evaluation]] = []
    message = "converged"
    try:
        if start is not None:
            u0 = np.array([p.to_unit(float(start[p.key])) for p in free])
            seeds.append((u0, evaluator(_params(free, u0), stage="seed")))
        if seed_points:
            sampler = qmc.LatinHypercube(d=len(free), seed=seed)
            for u in sampler.random(seed_points):
                seeds.append((u, evaluator(_params(free, u), stage="seed")))
        if not seeds:
            u0 = np.array([0.5] * len(free))
            seeds.append((u0, evaluator(_params(free, u0), stage="seed")))
        u0 = min(seeds, key=lambda s: (not s[1].complete, s[1].rms_mm))[0]
        _search(evaluator, free, u0, method)
    except BudgetExhaustedError as exc:
        message = f"stopped: {exc}"
    return CalibrationResult(default, evaluator.best(), list(evaluator.evaluations), message)


def _search(evaluator: Evaluator, free: list[FreeParameter], u0: np.ndarray,
            method: Method) -> None:
    def residuals(u: np.ndarray) -> np.ndarray:
        return np.asarray(evaluator(_params(free, u)).residuals_mm)

    def rms(u: np.ndarray) -> float:
        return evaluator(_params(free, u)).rms_mm

    if method == "least_squares":
        optimize.least_squares(residuals, u0, bounds=(0.0, 1.0), method="trf",
                               diff_step=0.05, x_scale=1.0, xtol=1e-3, ftol=1e-4)
    else:
        name = "Nelder-Mead" if method == "nelder-mead" else "Powell"
        options = {"xatol": 5e-3, "fatol": 1e-3} if name == "Nelder-Mead" else {"xtol": 5e-3}
        optimize.minimize(rms, u0, method=name, bounds=[(0.0, 1.0)] * len(free),
                          options=options)
