"""Rig runs for the report: read from a run database, or made on the simulator.

A run database is read through ``hardware.recorder.RunDatabase`` without marking stale runs
(the report never writes to it). Every ``point_done`` event holds the means of the settled
window of one plan point (pressures in kPa, alpha and theta in degrees, forces in N); the
protocol and its parameters name what was swept.

Without a database the report runs a short protocol on the simulator
(``python -m hardware.simulator`` in its own process over a pty, the host in this one), with
a response table made from the robot FEA where a result exists
(``validation.report.fea_table``), else from the model (:func:`write_model_table`), and
labels that data "simulated rig", never "experiment".
"""

from __future__ import annotations

import contextlib
import hashlib
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

#: The simulated protocols: (protocol, plan parameters). Short: 10 kPa steps, 0.4 s dwell
#: (0.8 s in the hold sweep, whose points drop 40 kPa: the valves slew 100 kPa/s).
SIMULATED_PLANS: tuple[tuple[str, dict[str, Any]], ...] = (
    ("single-sweep", {"max_kpa": 40.0, "step_kpa": 10.0, "dwell_s": 0.4, "groups": (1,)}),
    ("double-sweep", {"max_kpa": 40.0, "step_kpa": 10.0, "dwell_s": 0.4, "groups": (1, 2)}),
    ("hold-sweep", {"max_kpa": 40.0, "step_kpa": 10.0, "dwell_s": 0.8, "groups": (1, 2),
                    "hold_kpa": (10.0, 20.0, 30.0)}),
)

#: The simulated blocked-force runs (Figs. 21-24): the fixture angles (deg); the plate is
#: fixed where group 1 alone bends it that far, then increments of up to FIXTURE_INCREMENT_KPA
#: in 5 kPa steps on groups 1, 1+2 and 1+2+3 (the paper's series).
SIMULATED_FIXTURE_DEG = (15.0, 30.0)
FIXTURE_INCREMENT_KPA = 25.0
FIXTURE_PLAN: dict[str, Any] = {"step_kpa": 5.0, "dwell_s": 0.4, "fixture_s": 1.0,
                                "base_group": 1, "group_sets": ((1,), (1, 2), (1, 2, 3))}
#: The known loads (N) of the simulated force sensors' calibration: 0 to this, 11 loads.
CALIBRATION_MAX_N = 20.0

#: The note of the runs the report makes on the simulator.
SIMULATED_NOTE = "pasoro report: simulated rig"
#: How long the simulator may take to start, and to stop on SIGTERM (s).
SIMULATOR_START_TIMEOUT_S = 60.0
SIMULATOR_STOP_TIMEOUT_S = 10.0


@dataclass
class RigRun:
    """One run's settled plan points."""

    run_id: int
    protocol: str
    parameters: dict[str, Any]
    exit_status: str
    points: list[dict[str, Any]] = field(default_factory=list)
    source: str = "rig"  # or "simulated_rig"
    database: str = ""

    def as_dict(self) -> dict[str, Any]:
        return {"run": self.run_id, "protocol": self.protocol, "parameters": self.parameters,
                "exit_status": self.exit_status, "points": len(self.points),
                "source": self.source, "database": self.database}


def read_runs(db_path: Path, run_ids: list[int] | None = None,
              source: str = "rig") -> list[RigRun]:
    """The runs (all, or ``run_ids``) of a run database, read-only."""
    from hardware.recorder import RunDatabase

    db = RunDatabase(db_path, mark_stale=False)
    try:
        ids = run_ids if run_ids else [r.id for r in db.list_runs()]
        out = []
        for rid in ids:
            meta = db.run(rid, field="--run")  # ValueError naming --run for an unknown id
            points = [e["detail"] for e in db.events(rid, "point_done")]
            points.sort(key=lambda d: d.get("point", 0))
            # a run the report itself made on the simulator stays "simulated rig" when its
            # database is given back as --rig-db
            src = "simulated_rig" if SIMULATED_NOTE in str(meta.get("note", "")) else source
            out.append(RigRun(rid, meta["protocol"], meta["parameters"],
                              meta.get("exit_status", ""), points, src, str(db_path)))
        return out
    finally:
        db.close()


def _pressure(point: dict, group: int) -> float:
    value = point.get(f"p{group}_kpa")
    if value is None:
        value = point.get("targets_kpa", [0.0, 0.0, 0.0])[group - 1]
    return float(value)


def bending_points(run: RigRun) -> dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """Series -> (swept pressure kPa, alpha deg, theta deg) of a sweep run."""
    groups = tuple(run.parameters.get("groups") or ())
    pts = [p for p in run.points if p.get("alpha_deg") is not None]
    out: dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
    if run.protocol in ("single-sweep", "double-sweep") and groups:
        name = "one group" if run.protocol == "single-sweep" else "two groups"
        # the closing 0 kPa reference point repeats the first; keep the first only
        seen, rows = set(), []
        for p in pts:
            x = round(_pressure(p, groups[0]), 6)
            if p.get("label", "").endswith("(end)") or (x in seen and x == 0.0):
                continue
            seen.add(x)
            rows.append((_pressure(p, groups[0]), p["alpha_deg"], p.get("theta_deg")))
        if rows:
            a = np.array(rows, dtype=float)
            out[name] = (a[:, 0], a[:, 1], a[:, 2])
    elif run.protocol == "hold-sweep" and len(groups) == 2:
        hold, sweep = groups
        for h in run.parameters.get("hold_kpa") or ():
            rows = [(_pressure(p, sweep), p["alpha_deg"], p.get("theta_deg")) for p in pts
                    if abs(p.get("targets_kpa", [0, 0, 0])[hold - 1] - h) < 1e-6]
            if rows:
                a = np.array(rows, dtype=float)
                out[f"group {hold} held at {h:g} kPa"] = (a[:, 0], a[:, 1], a[:, 2])
    return out


def blocked_force_points(run: RigRun) -> dict[str, tuple[float, np.ndarray, np.ndarray]]:
    """Series -> (fixture alpha deg, increment kPa, total force N) of a blocked-force run."""
    if run.protocol != "blocked-force" or not run.points:
        return {}
    params = run.parameters
    base_group = int(params.get("base_group", 1))
    base_kpa = float(params.get("base_kpa", 0.0))
    fixture_alpha = run.points[1].get("alpha_deg") if len(run.points) > 1 else None
    out: dict[str, tuple[float, np.ndarray, np.ndarray]] = {}
    for gs in params.get("group_sets") or ():
        tag = "+groups " + ",".join(map(str, gs)) if len(gs) > 1 else f"+group {gs[0]}"
        label = f"groups {'+'.join(map(str, gs))} +"
        rows = [(0.0, 0.0)]
        for p in run.points:
            if not str(p.get("label", "")).startswith(label):
                continue
            inc = float(p["targets_kpa"][gs[0] - 1]) - (base_kpa if gs[0] == base_group else 0)
            force = sum(float(p.get(f"force{k}_n") or 0.0) for k in (1, 2, 3))
            rows.append((inc, force))
        if len(rows) > 1 and fixture_alpha is not None:
            a = np.array(rows)
            out[f"bent by group {base_group}, {tag}"] = (float(fixture_alpha), a[:, 0], a[:, 1])
    return out


# -- the simulated rig ---------------------------------------------------------------------


def write_model_table(path: Path, params: Any, step_kpa: float = 5.0,
                      max_kpa: float = 40.0) -> str:
    """A simulator response table: the model's forward chain on a 3-group grid (kPa).

    Returns the table's provenance text. Rows the table format refuses (alpha >= 90 deg)
    are left out; the simulator takes the nearest row there.
    """
    from hardware.simulator.make_table import write_response_table
    from model.chain import forward_chain

    levels = np.arange(0.0, max_kpa + 1e-9, step_kpa)
    grid = np.array(np.meshgrid(levels, levels, levels, indexing="ij")).reshape(3, -1).T
    r = forward_chain(grid, params)
    rows = []
    for p, a, t, length, ok in zip(grid, r.alpha_rad, r.theta_rad, r.length_mm,
                                   r.theta_defined, strict=True):
        alpha = float(np.degrees(a))
        if alpha < 89.9:
            rows.append([*p, alpha, float(np.degrees(t)) if ok else 0.0, float(length),
                         0.0, 0.0, 0.0])
    write_response_table(path, rows)
    return f"model forward chain on a {step_kpa:g} kPa grid to {max_kpa:g} kPa ({len(rows)} rows)"


def _simulator(table: Path, work: Path, seed: int,
               fixture_base_kpa: list[float] | None = None
               ) -> contextlib.AbstractContextManager[Path]:
    """``python -m hardware.simulator.serve`` in its own process; yields the port file.

    Its stderr is appended to ``work``'s log (kept with the cache, named in failures)."""
    from hardware.simulator.process import simulator_process

    spec: dict = {"seed": seed, "response_table": str(table)}  # hardware.spec.SimulateSpec
    if fixture_base_kpa is not None:
        spec["fixture_base_kpa"] = fixture_base_kpa
    return simulator_process(work / "port.txt", work / "simulator-stderr.log", spec,
                             name="the report's simulated rig", keep_log=True,
                             start_timeout_s=SIMULATOR_START_TIMEOUT_S,
                             stop_timeout_s=SIMULATOR_STOP_TIMEOUT_S)


def simulated_runs(work: Path, params: Any, progress: Callable | None = None,
                   seed: int = 1, fea: dict | None = None) -> tuple[list[RigRun], str]:
    """Run :data:`SIMULATED_PLANS` on the simulator; cached in ``work`` by the table's hash.

    The response table comes from the robot FEA results in ``fea`` where one is available
    (``validation.report.fea_table``; only the protocols its rows cover run, cut to the
    covered range), else from the model under ``params``' law. Returns the runs and the
    table's provenance, with the protocols left out.
    """
    from hardware.plans.plans import PlanParameters
    from hardware.plans.runner import run_protocol
    from validation.report import fea_table

    work.mkdir(parents=True, exist_ok=True)
    table = work / "response_table.csv"
    rows = fea_table.fea_table(fea or {})
    plans: list[tuple[str, dict]] = list(SIMULATED_PLANS)
    if rows is not None:
        provenance = fea_table.write_fea_table(table, rows)
        plans, left = fea_table.covered_plans(rows, SIMULATED_PLANS)
        if left:
            provenance += "; not covered by the FEA: " + "; ".join(left)
    else:
        provenance = write_model_table(table, params) + ", i.e. the model under the " \
            "paper's law (no robot FEA result to make it from)"
    key = hashlib.sha256(table.read_bytes() + repr((plans, FIXTURE_PLAN, SIMULATED_FIXTURE_DEG,
                                                    FIXTURE_INCREMENT_KPA)).encode()
                         + str(seed).encode()).hexdigest()[:16]
    db_path = work / f"runs-{key}.db"
    done = work / f"runs-{key}.done"
    if done.is_file() and db_path.is_file():  # the marker holds the whole provenance
        return read_runs(db_path, source="simulated_rig"), done.read_text()
    for stale in work.glob("runs-*.db*"):
        stale.unlink()
    fixtures, left = fixture_bases(table, rows)
    calibration = simulated_force_calibration()
    provenance += _fixture_provenance(fixtures, calibration) + "".join(f"; {w}" for w in left)
    total = len(plans) + len(fixtures)
    if plans:
        with _simulator(table, work, seed) as port_file:
            for k, (protocol, plan) in enumerate(plans):
                if progress is not None:
                    progress("simulated rig", k, total, protocol)
                run_protocol(protocol, None, db_path, PlanParameters(**plan),
                             port_file=port_file, note=SIMULATED_NOTE, progress=False,
                             rate_hz=100)
    for k, (alpha, base_kpa) in enumerate(fixtures, start=len(plans)):
        if progress is not None:
            progress("simulated rig", k, total, f"blocked force at {alpha:g} deg")
        plan = {**FIXTURE_PLAN, "base_kpa": base_kpa,
                "max_kpa": base_kpa + FIXTURE_INCREMENT_KPA}
        with _simulator(table, work, seed, [base_kpa, 0.0, 0.0]) as port_file:
            run_protocol("blocked-force", None, db_path, PlanParameters(**plan),
                         port_file=port_file, note=SIMULATED_NOTE, progress=False,
                         rate_hz=100, calibration=calibration)
    if progress is not None:
        progress("simulated rig", total, total, "done")
    done.write_text(provenance)
    return (read_runs(db_path, source="simulated_rig") if db_path.is_file() else []), provenance


def _fixture_provenance(fixtures: list[tuple[float, float]], calibration: Any) -> str:
    if not fixtures:
        return "; blocked force: not run"
    return ("; blocked force: the plate fixed where group 1 bends it to "
            + ", ".join(f"{a:g} deg ({p:g} kPa)" for a, p in fixtures)
            + ", forces of eq. (20) through the simulated thin-film sensors and their cubic "
            f"calibration on 11 known loads to {CALIBRATION_MAX_N:g} N "
            f"(RMS {calibration.force[0].rmse_n:.2f} N)")


def fixture_bases(table: Path, rows: Any = None) -> tuple[list[tuple[float, float]], list[str]]:
    """(fixture alpha deg, group 1 pressure kPa that bends the free platform that far) per
    :data:`SIMULATED_FIXTURE_DEG`, read off the response table's group-1 bend (within the
    FEA's one-group range when ``rows`` come from the FEA), and a reason per angle left out."""
    from hardware.simulator.response import TableResponse
    from validation.report import fea_table

    response = TableResponse.from_csv(table)
    top = 40.0
    if rows is not None:
        p = rows.pressures_kpa
        one = (p[:, 1] <= fea_table.SAME_KPA) & (p[:, 2] <= fea_table.SAME_KPA)
        top = float(p[one, 0].max()) if one.any() else 0.0
    grid = np.linspace(0.0, top, 401)
    alpha = np.degrees([response.evaluate((x, 0.0, 0.0)).alpha_rad for x in grid])
    out, left = [], []
    for a in SIMULATED_FIXTURE_DEG:
        if top <= 0.0 or alpha.max() < a or np.any(np.diff(alpha) <= 0):
            left.append(f"no group-1 bend to {a:g} deg in the table (to {top:g} kPa)")
            continue
        out.append((a, round(float(np.interp(a, alpha, grid)), 3)))
    return out, left


def simulated_force_calibration():
    """The simulated force sensors' calibration: a cubic fit of 11 known loads (0 to
    :data:`CALIBRATION_MAX_N` N) on their law, as an operator calibrates with weights."""
    from hardware.processing.calibration import RigCalibration
    from hardware.processing.force import fit_force_calibration
    from hardware.simulator.sensors import ForceSensor

    sensor = ForceSensor(np.random.default_rng(0))
    loads = np.linspace(0.0, CALIBRATION_MAX_N, 11)
    fit = fit_force_calibration([sensor.expected_raw(f) for f in loads], loads, degree=3)
    return RigCalibration(force=(fit, fit, fit))
