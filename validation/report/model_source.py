"""The closed-form model's curves of every report quantity, under a given pressure law.

Bending (Fig. 19): ``model.chain.forward_chain`` (law, then eqs. (1)-(3) inverted). Blocked
force (Figs. 21-24): the platform is held at the attitude one (or two) inflated groups reach
at alpha = 15 or 30 deg (``model.chain.length_at_lowest_pressure`` and the law inverted), and
``model.statics.load_for_increments`` (eqs. (20)-(23), eq. (26) made explicit) gives the
normal output force F_1 for the increments.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from model import law as model_law
from model.chain import forward_chain
from model.kinematics import attitude_from_lengths
from model.parameters import DEFAULT_PARAMETERS, PressureLaw, RobotParameters
from model.statics import load_for_increments

#: Fig. 19's pressures: 0 to 40 kPa (the robot cases' range).
BEND_MAX_KPA = 40.0
#: Fig. 19(b)'s held pressures (kPa).
HOLD_KPA = (10.0, 20.0, 30.0)
#: Figs. 21-24: bending angles of the fixture (deg) and the increments' span (kPa).
FIXTURE_ALPHA_DEG = (15.0, 30.0)
INCREMENT_MAX_KPA = 25.0
#: The groups inflated per series of the blocked-force figures: (bent by, increments on).
FORCE_SERIES = {
    "bent by group 1, +group 1": ((1,), (1,)),
    "bent by group 1, +groups 1,2": ((1,), (1, 2)),
    "bent by group 1, +groups 1,2,3": ((1,), (1, 2, 3)),
    "bent by groups 1,2, +groups 1,2": ((1, 2), (1, 2)),
}
#: The shipped blocked-force case's order (validation/cases/robot_blocked_force.toml): one
#: group after the other is raised by up to INCREMENT_MAX_KPA, the earlier ones held there.
#: Series -> (bent by, the group swept, the groups held at INCREMENT_MAX_KPA).
SEQUENTIAL_SERIES = {
    "+group 2, group 1 held at +25 kPa": ((1,), 2, (1,)),
    "+group 3, groups 1,2 held at +25 kPa": ((1,), 3, (1, 2)),
}


def params_with(law: PressureLaw, base: RobotParameters = DEFAULT_PARAMETERS) -> RobotParameters:
    """The default robot with another pressure law."""
    return replace(base, law=law)


def _pressures(groups: dict[int, np.ndarray | float], n: int) -> np.ndarray:
    p = np.zeros((n, 3))
    for g, v in groups.items():
        p[:, g - 1] = v
    return p


def sweep_range(law: PressureLaw, top_kpa: float) -> np.ndarray:
    """0 .. min(top, the law's maximum) kPa in 0.5 kPa steps (plus the end point)."""
    hi = min(top_kpa, float(law.max_pressure_kpa))
    lo = float(law.min_pressure_kpa)
    return np.unique(np.r_[np.arange(lo, hi, 0.5), hi])


def elongation(law: PressureLaw, top_kpa: float = 45.0) -> tuple[np.ndarray, np.ndarray]:
    """FAE elongation dL (mm) against pressure (kPa) on the law's range up to ``top_kpa``."""
    p = sweep_range(law, top_kpa)
    return p, model_law.elongation_mm(law, p)


def bending(params: RobotParameters, groups: tuple[int, ...],
            top_kpa: float = BEND_MAX_KPA) -> dict[str, np.ndarray]:
    """alpha, theta (deg) and L (mm) with ``groups`` at the same swept pressure (kPa)."""
    p = sweep_range(params.law, top_kpa)
    r = forward_chain(_pressures({g: p for g in groups}, p.size), params)
    theta = np.where(r.theta_defined, np.degrees(r.theta_rad), np.nan)
    return {"pressure_kpa": p, "alpha_deg": np.degrees(r.alpha_rad), "theta_deg": theta,
            "length_mm": r.length_mm}


def hold_sweep(params: RobotParameters, hold_kpa: float, held: int = 1, swept: int = 2,
               top_kpa: float = BEND_MAX_KPA) -> dict[str, np.ndarray]:
    """Fig. 19(b): group ``held`` at ``hold_kpa``, group ``swept`` swept 0..top (kPa)."""
    p = sweep_range(params.law, top_kpa)
    r = forward_chain(_pressures({held: hold_kpa, swept: p}, p.size), params)
    return {"pressure_kpa": p, "alpha_deg": np.degrees(r.alpha_rad),
            "theta_deg": np.degrees(r.theta_rad)}


def fixture_attitude(params: RobotParameters, alpha_deg: float,
                     bent_by: tuple[int, ...]) -> dict[str, float]:
    """The attitude that ``bent_by`` groups at one pressure reach at ``alpha_deg``.

    One or two groups elongated by dL over the others bend the platform by
    ``alpha = 2 dL / (3 R)`` (eqs. (1)-(3)); the pressure is the law inverted at dL.
    """
    alpha = math.radians(alpha_deg)
    d = 1.5 * params.radius_mm * alpha
    low = model_law.elongation_range_mm(params.law)[0]
    base_kpa = float(model_law.pressure_kpa(params.law, low + d))
    lengths = np.full(3, params.fae_rest_length_mm + low)
    lengths[[g - 1 for g in bent_by]] += d
    att = attitude_from_lengths(lengths, params.radius_mm)
    return {"theta_rad": float(att.theta_rad), "alpha_rad": float(att.alpha_rad),
            "length_mm": float(att.length_mm), "base_kpa": base_kpa}


def blocked_force(params: RobotParameters, alpha_deg: float, bent_by: tuple[int, ...],
                  increments_on: tuple[int, ...], top_kpa: float = INCREMENT_MAX_KPA,
                  held: tuple[int, ...] = ()) -> dict[str, np.ndarray | float]:
    """F_1 (N) against the pressure increment (kPa) on ``increments_on`` at a fixed attitude;
    the groups ``held`` carry the increment ``top_kpa`` throughout."""
    att = fixture_attitude(params, alpha_deg, bent_by)
    inc = np.linspace(0.0, top_kpa, 26)
    levels: dict[int, np.ndarray | float] = {g: top_kpa for g in held}
    levels.update({g: inc for g in increments_on})
    dp = _pressures(levels, inc.size) / 1000.0  # kPa -> MPa
    load = load_for_increments(att["theta_rad"], att["alpha_rad"], att["length_mm"], dp, params)
    return {"increment_kpa": inc, "force_n": np.asarray(load.force_n),
            "moment_nmm": np.asarray(load.moment_nmm), "base_kpa": att["base_kpa"],
            "length_mm": att["length_mm"]}
