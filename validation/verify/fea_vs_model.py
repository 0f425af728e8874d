"""FEA against the model on the robot cases: platform alpha and theta at the same pressures.

The robot's FEA is slow (minutes to hours), so these checks read cached results from a
directory (``--results DIR``) and are *skipped* without one, never passed. A result file is
any ``*.json`` in DIR (searched recursively) holding one object with

- ``pressures_kpa``: list of ``[P1, P2, P3]`` group pressures (kPa) per converged state;
- ``alpha_deg`` and ``theta_deg``: the FEA platform attitude at those states (deg);
- optional ``case`` (a name; default the file's stem);

or a ``pasoro fea run`` ``summary.json`` of a robot case: its converged steps give the group
pressures (group i: the mean of FAE i's cavities ``cavity_Ei_Lj``) and the attitude of the
rigid body ``platform_moving``, and its ``case`` path names it.

With ``--full`` and no ``--results``, the shipped robot cases ``robot_one_group`` and
``robot_two_groups`` are solved (about 20-40 min each on 2 cores, docs/robot-fea.md), their
results kept in ``$XDG_CACHE_HOME/pasoro/verify`` (a second run reads them while the case
files and package versions are unchanged), and compared the same way.

Each file gives two checks comparing ``alpha`` and ``theta`` with :func:`model.chain.forward`
at the same pressures (the paper's law, default robot). It reports the largest difference,
RMSE and the range where the comparison is valid: pressures inside the law's range, and
theta only where the bend is at least :data:`THETA_MIN_ALPHA_DEG` (theta is undefined for a
straight robot).
The tolerance is an agreement band between two models, not a verification bound.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from pathlib import Path

import numpy as np

from model import chain
from model.parameters import DEFAULT_PARAMETERS, KPA_PER_MPA
from validation import fea_results
from validation.verify.core import Check, Measurement, Skip

#: Largest |alpha_FEA - alpha_model| (deg) counted as agreement of the two models.
ALPHA_BAND_DEG = 10.0
#: Below this bend the bending direction theta is not compared.
THETA_MIN_ALPHA_DEG = 2.0
#: Largest |theta_FEA - theta_model| (deg) counted as agreement, where theta is compared.
THETA_BAND_DEG = 10.0


def from_run_summary(summary: dict) -> dict | None:
    """A ``pasoro fea run`` summary of a robot case as a result object (None: not one)."""
    steps = summary.get("steps")
    if not isinstance(steps, list) or not steps:
        return None
    pressures, alpha, theta = [], [], []
    for step in steps:
        body = (step.get("rigid_bodies") or {}).get("platform_moving")
        cavities = step.get("pressure_kpa")
        if body is None or not isinstance(cavities, dict):
            return None
        groups = []
        for i in (1, 2, 3):
            values = [v for k, v in cavities.items() if k.startswith(f"cavity_E{i}_")]
            groups.append(float(np.mean(values)) if values else 0.0)
        pressures.append(groups)
        alpha.append(float(body["alpha_deg"]))
        theta.append(float(body["theta_deg"]))
    name = Path(str(summary.get("case") or "robot")).stem
    return {"case": name, "pressures_kpa": pressures, "alpha_deg": alpha, "theta_deg": theta}


def _load(path: Path) -> dict:
    data = json.loads(path.read_text(encoding="utf-8"))
    data = from_run_summary(data) or data
    for key in ("pressures_kpa", "alpha_deg", "theta_deg"):
        if key not in data:
            raise ValueError(f"{path}: missing key {key!r} (need pressures_kpa, alpha_deg, "
                             "theta_deg)")
    return data


def compare(data: dict) -> Measurement:
    """The model at the FEA's pressures: differences of alpha and theta, and where valid."""
    p_kpa = np.asarray(data["pressures_kpa"], dtype=float).reshape(-1, 3)
    fea_alpha = np.asarray(data["alpha_deg"], dtype=float)
    fea_theta = np.asarray(data["theta_deg"], dtype=float)
    law = DEFAULT_PARAMETERS.law
    valid = np.all((p_kpa >= law.min_pressure_kpa) & (p_kpa <= law.max_pressure_kpa), axis=1)
    if not valid.any():
        raise Skip("no FEA state inside the law's pressure range "
                   f"[{law.min_pressure_kpa:g}, {law.max_pressure_kpa:.2f}] kPa")
    r = chain.forward(p_kpa[valid] / KPA_PER_MPA)
    d_alpha = fea_alpha[valid] - np.degrees(r.alpha_rad)
    bent = (fea_alpha[valid] >= THETA_MIN_ALPHA_DEG) & r.theta_defined
    d_theta = (fea_theta[valid][bent] - np.degrees(r.theta_rad[bent]) + 180.0) % 360.0 - 180.0
    span = float(np.ptp(np.degrees(r.alpha_rad))) or 1.0
    top = p_kpa[valid].max()
    return Measurement(float(np.abs(d_alpha).max()), f"P in [0, {top:g}] kPa (law valid to "
                       f"{law.max_pressure_kpa:.2f}); theta where alpha >= "
                       f"{THETA_MIN_ALPHA_DEG:g} deg", {
                           "states": int(valid.sum()), "states_outside_law": int((~valid).sum()),
                           "alpha_rmse_deg": float(math.sqrt(np.mean(d_alpha**2))),
                           "alpha_max_abs_diff_deg": float(np.abs(d_alpha).max()),
                           "alpha_pct_of_range": float(100 * np.abs(d_alpha).max() / span),
                           "theta_max_abs_diff_deg": (float(np.abs(d_theta).max())
                                                      if d_theta.size else None),
                       })


def _theta(data: dict) -> Measurement:
    m = compare(data)
    if m.details["theta_max_abs_diff_deg"] is None:
        raise Skip(f"no FEA state bent by >= {THETA_MIN_ALPHA_DEG:g} deg: theta undefined")
    return Measurement(m.details["theta_max_abs_diff_deg"], m.valid_range, m.details)


#: The shipped robot cases that ``--full`` solves.
SOLVED_CASES = ("robot_one_group", "robot_two_groups")


def verify_cache() -> Path:
    """``$XDG_CACHE_HOME/pasoro/verify`` (default ``~/.cache/pasoro/verify``)."""
    from validation.parts import pasoro_cache

    return pasoro_cache("verify")


def solved_result(name: str, cache_dir: Path | None = None) -> dict:
    """The shipped robot case ``name`` solved (or read from the cache) as a result object."""
    from validation.report import fea_source

    case = fea_source.shipped_case(name)
    if case is None:
        raise Skip(f"validation/cases/{name}.toml is not shipped")
    result = fea_source.run_or_load(case, cache_dir or verify_cache())
    data = from_run_summary(result.summary) if result.summary else None
    if data is None:
        raise Skip(f"{name}: no converged robot step ({result.reason or result.status})")
    return data


def _check(name: str, path: Path | None, quantity: str = "alpha",
           source: Callable[[], dict] | None = None, level: str = "quick") -> Check:
    def measure() -> Measurement:
        if source is not None:
            data = source()
        elif path is None:
            raise Skip("no --results DIR given (--full also solves the shipped robot "
                       "cases: the *.3d checks)")
        else:
            data = _load(path)
        return compare(data) if quantity == "alpha" else _theta(data)
    what = "bending angle alpha" if quantity == "alpha" else "bending direction theta"
    return Check(f"fea-vs-model.robot.{name}.{quantity}",
                 f"platform {what} of the robot FEA vs model.chain.forward at the same "
                 "pressures (deg; an agreement band, see valid_range and details)", "model",
                 ALPHA_BAND_DEG if quantity == "alpha" else THETA_BAND_DEG, measure, unit="deg",
                 level=level)


def checks(results_dir: str | Path | None = None) -> list[Check]:
    """One check per result file in ``results_dir``; without it a skipped placeholder in
    ``--quick`` and the solved shipped robot cases in ``--full``."""
    if results_dir is None:
        out = [_check("cases", None)]
        for name in SOLVED_CASES:
            def source(name: str = name) -> dict:
                return solved_result(name)
            out += [_check(f"{name}.3d", None, q, source, "full") for q in ("alpha", "theta")]
        return out
    out = []
    # the JSON objects under the folder (validation.fea_results, shared with pasoro report)
    for found in fea_results.json_objects(results_dir):
        try:
            summary = from_run_summary(found.data)
        except AttributeError:
            continue  # steps that are not objects: not a result file
        if summary is None and found.is_run_summary:
            continue  # a run summary, but not of a robot case
        name = str((summary or found.data).get("case") or found.path.stem)
        out += [_check(name, found.path), _check(name, found.path, "theta")]
    if not out:
        def none() -> Measurement:
            raise Skip(f"no robot result (*.json with pressures_kpa, alpha_deg, theta_deg) in "
                       f"{results_dir}")
        out.append(Check("fea-vs-model.robot.cases.alpha", "robot FEA vs model (no results)",
                         "model", ALPHA_BAND_DEG, none, unit="deg"))
    return out
