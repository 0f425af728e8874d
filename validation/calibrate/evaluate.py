"""One calibration evaluation: the base case with the parameters set -> FEA curve -> score.

Each evaluation is appended to a JSON-lines log as soon as it is made (flushed), so a stopped
calibration keeps every curve it computed. A point whose case is invalid or whose solve fails
still scores (its converged steps, continued as :mod:`.objective` says, or dL = 0 if none).
"""

from __future__ import annotations

import functools
import json
import math
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from validation.calibrate.objective import score
from validation.calibrate.target import Target
from validation.sweep import overrides

Progress = Callable[..., None]
#: ``curve(case_dict, base_dir, cache_dir) -> (pressures_kpa, elongation_mm, info)``.
CurveFunction = Callable[[dict[str, Any], str, str | None], tuple[list[float], list[float],
                                                                   dict[str, Any]]]


#: A calibration key, not a case key: a factor on the Yeoh C20 and C30 of the case's silicone
#: (after any stiffness scale), i.e. how much the silicone hardens at large stretch.
HARDENING_SCALE = "material.hardening_scale"


def apply_params(case: dict[str, Any], params: dict[str, float]) -> dict[str, Any]:
    """A copy of ``case`` with ``params`` set (:func:`validation.sweep.overrides.apply`, then
    :data:`HARDENING_SCALE`, which writes the material out as explicit Yeoh coefficients)."""
    out = overrides.apply(case, {k: v for k, v in params.items() if k != HARDENING_SCALE})
    if HARDENING_SCALE in params:
        factor = float(params[HARDENING_SCALE])
        if not factor > 0:
            raise ValueError(f"{HARDENING_SCALE} = {factor!r} is not allowed: must be > 0")
        material = dict(out.get("material", {}))
        if material.get("name") is not None:
            material = overrides.scaled_material(material, 1.0)
        for key in ("c20_mpa", "c30_mpa"):
            if material.get(key) is not None:
                material[key] = float(material[key]) * factor
        out["material"] = material
    return out


class BudgetExhaustedError(Exception):
    """The evaluation budget is used up (the search stops with the best point so far)."""


@dataclass
class Evaluation:
    """One FEA evaluation (kPa, mm, s)."""

    index: int
    stage: str  # "default" | "seed" | "search" | "check"
    params: dict[str, float]
    pressures_kpa: list[float]
    elongation_mm: list[float]
    residuals_mm: list[float]
    rms_mm: float
    rms_percent: float
    complete: bool
    converged: bool
    message: str
    wall_s: float
    info: dict[str, Any] = field(default_factory=dict)


def elongation_curve(solution: Any) -> tuple[list[float], list[float], str]:
    """Per converged step: the highest cavity pressure (kPa) and ``elongation_mm`` (a rigid
    top's axial translation if the case has one, else the mean axial displacement of ``top``)
    and the elongation source."""
    from fea.run import MeanAxialDisplacement, elongation

    region = solution.problem.region
    if "top" not in region.boundaries and not any(
            "top" in body.boundaries for body in solution.problem.rigid_bodies):
        raise ValueError("the case has no boundary 'top' and no rigid top: no elongation")
    top = MeanAxialDisplacement(region, "top") if "top" in region.boundaries else None
    pressures, values, source = [], [], "none"
    for step in solution.steps:
        found = elongation(step, top, solution.problem.rigid_bodies)
        if found is None:
            continue
        pressures.append(max(step.pressures_mpa.values()) * 1000.0 if step.pressures_mpa else 0.0)
        values.append(found[0])
        source = found[1]
    return pressures, values, source


#: ``parse(case_dict, base_dir) -> fea.case.Case`` (the edge passes the CLI's, which turns
#: errors into one line naming the key).
CaseParser = Callable[[dict[str, Any], str], Any]


def plain_parse_case(case: dict[str, Any], base_dir: str) -> Any:
    """``fea.case.parse_case`` (the default parser)."""
    from fea.case import parse_case

    return parse_case(case, base_dir=base_dir)


def fea_curve(case: dict[str, Any], base_dir: str, cache_dir: str | None,
              parse: CaseParser = plain_parse_case,
              ) -> tuple[list[float], list[float], dict[str, Any]]:
    """Mesh (a ``[part]`` through :func:`validation.parts.resolve_part`) and solve a case."""
    from fea import solve
    from fea.run import build_job, build_problem
    from validation.fea_run import case_region
    from validation.parts import resolve_part

    resolved, mesh = resolve_part(case, base_dir, cache_dir)
    parsed = parse(resolved, base_dir)
    solution = solve(build_problem(parsed, case_region(parsed)), build_job(parsed, None))
    pressures, values, source = elongation_curve(solution)
    info = {"converged": bool(solution.converged), "message": solution.message,
            "dofs": int(solution.dofs), "newton_iterations": int(solution.newton_iterations_total),
            "elongation_source": source}
    if mesh is not None:
        info["mesh_elements"] = mesh.get("elements")
    return pressures, values, info


class Evaluator:
    """Scores parameter sets against a target, memoized, logged, within a budget.

    Args:
        base_case: the case file's tables (not modified).
        base_dir: where the case's relative paths resolve.
        target: the curve to match.
        log_path: the JSON-lines log (appended to; None: no log).
        cache_dir: the mesh cache (None: :func:`validation.parts.default_cache_dir`).
        budget: most FEA evaluations (memo hits are free).
        curve: the curve function (default :func:`fea_curve` with ``parse``; tests pass
            cheaper ones).
        parse: the case parser of :func:`fea_curve`.
        progress: ``progress(stage, done, total, info)`` after each evaluation.
    """

    def __init__(self, base_case: dict[str, Any], base_dir: str, target: Target,
                 log_path: Path | None = None, cache_dir: str | None = None,
                 budget: int = 40, curve: CurveFunction | None = None,
                 progress: Progress | None = None, parse: CaseParser = plain_parse_case) -> None:
        self.base_case, self.base_dir, self.target = base_case, base_dir, target
        self.log_path, self.cache_dir, self.budget = log_path, cache_dir, budget
        self.curve = curve or functools.partial(fea_curve, parse=parse)
        self.progress = progress
        self.evaluations: list[Evaluation] = []
        self._memo: dict[tuple, Evaluation] = {}

    def __call__(self, params: dict[str, float], stage: str = "search") -> Evaluation:
        memo_key = tuple(sorted((k, round(float(v), 9)) for k, v in params.items()))
        if memo_key in self._memo:
            return self._memo[memo_key]
        if len(self.evaluations) >= self.budget:
            raise BudgetExhaustedError(f"{self.budget} evaluations used")
        start = time.perf_counter()
        try:
            case = apply_params(self.base_case, params)
            pressures, values, info = self.curve(case, self.base_dir, self.cache_dir)
        except (ValueError, RuntimeError, ArithmeticError) as exc:
            pressures, values = [], []
            info = {"converged": False, "message": f"{type(exc).__name__}: {exc}"}
        s = score(pressures, values, self.target)
        ev = Evaluation(
            index=len(self.evaluations), stage=stage,
            params={k: float(v) for k, v in params.items()},
            pressures_kpa=[float(p) for p in pressures], elongation_mm=[float(v) for v in values],
            residuals_mm=[float(r) for r in s.residuals_mm], rms_mm=s.rms_mm,
            rms_percent=s.rms_percent, complete=s.complete,
            converged=bool(info.get("converged", False)), message=str(info.get("message", "")),
            wall_s=time.perf_counter() - start,
            info={k: v for k, v in info.items() if k not in ("converged", "message")},
        )
        self.evaluations.append(ev)
        self._memo[memo_key] = ev
        if self.log_path is not None:
            with open(self.log_path, "a", encoding="utf-8") as fh:
                fh.write(json.dumps(asdict(ev), allow_nan=True) + "\n")
                fh.flush()
        if self.progress is not None:
            self.progress("calibrate", len(self.evaluations), self.budget,
                          f"{stage} rms {ev.rms_percent:.1f}% {_fmt(ev.params)}")
        return ev

    def best(self) -> Evaluation | None:
        """The lowest-RMS complete evaluation (None if no evaluation reached the target's
        highest pressure)."""
        done = [e for e in self.evaluations if e.complete and math.isfinite(e.rms_mm)]
        return min(done, key=lambda e: e.rms_mm) if done else None


def _fmt(params: dict[str, float]) -> str:
    return " ".join(f"{k.rsplit('.', 1)[-1]}={v:.4g}" for k, v in params.items())
