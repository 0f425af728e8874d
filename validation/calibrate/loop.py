"""Close the loop (issue 11 part 3): the model under the paper's law and under a law fitted to
the calibrated FEA's dL(P), at the Fig. 19 pressures (kPa in, degrees out).

Fig. 19(a): one group, and two groups, swept 0-40 kPa; Fig. 19(b): one group held at 10, 20
and 30 kPa while the other is swept. Groups are numbered and phased as in :mod:`model`
(eqs. (1)-(3)); the bending angle is alpha of ``model.chain.forward_chain``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import ArrayLike

from model.chain import forward_chain
from model.law import LawFit, fit_law
from model.parameters import DEFAULT_PARAMETERS, RobotParameters

#: Swept pressures of Fig. 19 (kPa) and the held pressures of Fig. 19(b).
SWEEP_KPA = (10.0, 20.0, 30.0, 40.0)
HOLD_KPA = (10.0, 20.0, 30.0)


@dataclass(frozen=True)
class LoopRow:
    """One load case: group pressures (kPa) and alpha (deg) under the two laws."""

    case: str
    pressures_kpa: tuple[float, float, float]
    alpha_paper_deg: float
    alpha_fea_law_deg: float


def fea_law(pressures_kpa: ArrayLike, elongation_mm: ArrayLike, degree: int = 2) -> LawFit:
    """The FAE law fitted to an FEA curve (``(0, 0)`` added: an unloaded FAE has dL = 0),
    by :func:`model.law.fit_law` with ``zero_offset``."""
    p = np.concatenate([[0.0], np.asarray(pressures_kpa, dtype=float)])
    e = np.concatenate([[0.0], np.asarray(elongation_mm, dtype=float)])
    return fit_law(p, e, degree=degree, zero_offset=True)


def load_cases() -> list[tuple[str, tuple[float, float, float]]]:
    """Fig. 19's load cases as (name, group pressures in kPa)."""
    cases = [(f"one group {p:g}", (p, 0.0, 0.0)) for p in SWEEP_KPA]
    cases += [(f"two groups {p:g}", (p, p, 0.0)) for p in SWEEP_KPA]
    cases += [(f"hold {h:g} / sweep {p:g}", (p, h, 0.0)) for h in HOLD_KPA for p in SWEEP_KPA]
    return cases


def compare(law_fit: LawFit, params: RobotParameters = DEFAULT_PARAMETERS) -> list[LoopRow]:
    """alpha (deg) of every Fig. 19 load case under ``params.law`` and under ``law_fit``."""
    fitted = replace(params, law=law_fit.law)
    rows = []
    for name, pressures in load_cases():
        a = forward_chain(np.array(pressures), params).alpha_rad
        b = forward_chain(np.array(pressures), fitted).alpha_rad
        rows.append(LoopRow(name, pressures, math.degrees(float(a)), math.degrees(float(b))))
    return rows


def robot_fea_alpha(summaries: list[dict]) -> dict[str, float]:
    """alpha (deg) of ``platform_moving`` at every Fig. 19 load case that a robot run reached:
    ``summaries`` are ``pasoro fea run`` summary.json dicts; a converged step counts where
    its group pressures (the largest ``cavity_E{i}_*`` pressure of group i) equal the case's
    to 1e-6 kPa. A hold case also matches with groups 1 and 2 swapped (the model's alpha is
    the same under that mirror; ``robot_hold_sweep`` holds group 1)."""
    from validation.report.fea_source import group_pressures_kpa

    cases = load_cases()
    out: dict[str, float] = {}
    for summary in summaries:
        for step in summary.get("steps", []):
            body = (step.get("rigid_bodies") or {}).get("platform_moving")
            if not isinstance(body, dict) or body.get("alpha_deg") is None:
                continue
            p = group_pressures_kpa(step)
            for name, pressures in cases:
                want = [np.array(pressures)]
                if name.startswith("hold"):
                    want.append(np.array([pressures[1], pressures[0], pressures[2]]))
                if any(np.allclose(p, w, rtol=0.0, atol=1e-6) for w in want):
                    out[name] = float(body["alpha_deg"])
    return out
