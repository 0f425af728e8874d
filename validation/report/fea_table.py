"""A simulator response table made from the robot FEA, and the protocols it covers.

The simulated rig answers each pressure triple with the platform's attitude from its response
table (``hardware.simulator.response.TableResponse``). Made from the FEA, the rows are the
converged steps of the robot cases with a free ``platform_moving``: group pressures (kPa, the
largest cavity of each FAE, as ``fea_source.group_pressures_kpa``), alpha and theta (deg) of
the platform, and the central length L (mm) of the constant-curvature arc through the
platform's reference point (the model's convention, ``model.pose``):

    |c| = 2 (L / alpha) sin(alpha / 2)   ->   L = |c| (alpha / 2) / sin(alpha / 2),

with ``c`` the reference point (mm) measured from the fixed platform's centre, the origin of
the robot mesh. The platform is free, so the force columns are 0 N.

The table interpolates linearly between its rows and takes the nearest row outside their hull,
so a protocol whose pressures the FEA never reached would report another state's attitude.
:func:`covered_plans` therefore keeps only the simulated protocols (and their ranges) that the
FEA's rows cover, and names the rest.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from validation.report import fea_source

#: The robot cases whose steps become rows (a free platform; the blocked force is posed).
BENDING_CASES = ("robot_one_group", "robot_two_groups", "robot_hold_sweep")
#: Pressures within this many kPa count as equal (FEA loads are exact multiples of the steps).
SAME_KPA = 1e-6


def central_length_mm(reference_point_mm: Any, alpha_rad: Any) -> np.ndarray:
    """Central arc length L (mm) of a constant-curvature bend whose end centre sits at
    ``reference_point_mm`` (..., 3) with the end tilted by ``alpha_rad`` (model.pose)."""
    c = np.linalg.norm(np.asarray(reference_point_mm, dtype=float), axis=-1)
    half = 0.5 * np.asarray(alpha_rad, dtype=float)
    return c / np.sinc(half / np.pi)  # (alpha/2) / sin(alpha/2) = 1 / sinc


def step_row(step: dict) -> list[float] | None:
    """One table row (p0, p1, p2 kPa, alpha, theta deg, L mm, 0, 0, 0 N) of a robot step, or
    None when the step has no platform_moving pose."""
    body = fea_source.rigid_body_entry(step)
    if body is None or body.get("alpha_deg") is None or body.get("reference_point_mm") is None:
        return None
    alpha = float(body["alpha_deg"])
    theta = body.get("theta_deg")
    length = float(central_length_mm(body["reference_point_mm"], np.radians(alpha)))
    return [*fea_source.group_pressures_kpa(step), alpha,
            0.0 if theta is None or alpha == 0.0 else float(theta), length, 0.0, 0.0, 0.0]


@dataclass
class FeaTable:
    """Rows (columns of ``hardware.simulator.make_table.HEADER``) and where they came from."""

    rows: list[list[float]] = field(default_factory=list)
    cases: list[str] = field(default_factory=list)
    rest_length_mm: float | None = None
    given: list[str] = field(default_factory=list)  # "case (folder)" of --fea-results

    @property
    def pressures_kpa(self) -> np.ndarray:
        return np.array([r[:3] for r in self.rows]).reshape(-1, 3)

    def provenance(self) -> str:
        given = f"; given by --fea-results: {', '.join(self.given)}" if self.given else ""
        return (f"robot FEA ({', '.join(self.cases)}): {len(self.rows)} rows, platform_moving "
                f"alpha and theta, L of the arc through its reference point{given}")


def fea_table(fea: dict[str, Any]) -> FeaTable | None:
    """The rows of every available bending case's converged steps (the first of equal pressure
    triples kept) plus the rest state; None when no bending case is available."""
    table = FeaTable()
    for name in BENDING_CASES:
        result = fea.get(name)
        if result is None or not result.available:
            continue
        rows = [r for r in (step_row(s) for s in result.summary.get("steps", [])) if r]
        if not rows:
            continue
        table.cases.append(name)
        if getattr(result, "given", False):
            table.given.append(f"{name} ({result.provenance})")
        for row in rows:
            if not any(np.all(np.abs(np.subtract(row[:3], r[:3])) <= SAME_KPA)
                       for r in table.rows):
                table.rows.append(row)
        if table.rest_length_mm is None:
            rest = _rest_point(result)
            table.rest_length_mm = None if rest is None else float(np.linalg.norm(rest))
    if not table.rows:
        return None
    if not any(max(r[:3]) <= SAME_KPA for r in table.rows):
        if table.rest_length_mm is None:
            raise ValueError("the robot FEA steps carry no reference point at rest: give the "
                             "rigid body's reference_point_mm in the case")
        table.rows.insert(0, [0.0, 0.0, 0.0, 0.0, 0.0, table.rest_length_mm, 0.0, 0.0, 0.0])
    return table


def _rest_point(result: Any) -> np.ndarray | None:
    """The platform's reference point at rest (mm): the case's, or a step's less its
    translation."""
    for s in result.summary.get("steps", []):
        body = fea_source.rigid_body_entry(s)
        if body and body.get("reference_point_mm") is not None and body.get("translation_mm"):
            return np.subtract(body["reference_point_mm"], body["translation_mm"])
    return None


def write_fea_table(path: Path, table: FeaTable) -> str:
    """Write the table for ``--response-table``; return its provenance."""
    from hardware.simulator.make_table import write_response_table

    write_response_table(path, table.rows)
    return table.provenance()


def _on(p: np.ndarray, levels: dict[int, float]) -> np.ndarray:
    """Rows where each group in ``levels`` sits at its level and the others at 0 kPa."""
    want = np.array([levels.get(g, 0.0) for g in (1, 2, 3)])
    return np.all(np.abs(p - want) <= SAME_KPA, axis=1)


def covered_plans(table: FeaTable, plans: tuple[tuple[str, dict], ...]
                  ) -> tuple[list[tuple[str, dict]], list[str]]:
    """The plans whose points the table's rows cover, each cut to the covered range, and a
    reason for every plan (or hold) left out.

    A sweep of groups G to P is covered when rows exist with G at every level 0..P of the
    plan's step and the other groups at 0; a hold-sweep hold H when rows exist with group 1 at
    H and group 2 at every level of the sweep.
    """
    from hardware.plans.plans import sweep_levels

    p = table.pressures_kpa
    kept: list[tuple[str, dict]] = []
    left: list[str] = []
    for protocol, plan in plans:
        step = plan["step_kpa"]
        levels = sweep_levels(plan["max_kpa"], step)
        if protocol in ("single-sweep", "double-sweep"):
            groups = plan["groups"]
            reached = [x for x in levels
                       if _on(p, dict.fromkeys(groups, x)).any()]
            top = _contiguous_top(levels, reached)
            if top <= 0.0:
                left.append(f"{protocol}: no FEA rows with groups {list(groups)} inflated")
                continue
            if top < plan["max_kpa"]:
                left.append(f"{protocol}: the FEA reached {top:g} of {plan['max_kpa']:g} kPa; "
                            f"swept to {top:g} kPa")
            kept.append((protocol, {**plan, "max_kpa": top}))
        elif protocol == "hold-sweep":
            held, swept = plan["groups"]
            holds = []
            for h in plan["hold_kpa"]:
                reached = [x for x in levels if _on(p, {held: h, swept: x}).any()]
                if _contiguous_top(levels, reached) >= plan["max_kpa"]:
                    holds.append(h)
                else:
                    left.append(f"hold-sweep: no FEA sweep of group {swept} to "
                                f"{plan['max_kpa']:g} kPa with group {held} held at {h:g} kPa")
            if holds:
                kept.append((protocol, {**plan, "hold_kpa": tuple(holds)}))
        else:
            left.append(f"{protocol}: not made from the FEA")
    return kept, left


def _contiguous_top(levels: list[float], reached: list[float]) -> float:
    """The highest level up to which every level from the first is reached (0 if the first
    is not)."""
    top = 0.0
    for x in levels:
        if x not in reached:
            break
        top = x
    return top
