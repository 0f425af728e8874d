"""``build_report``: gather the four sources, compare them, draw, and write the page.

Order of work (each stage reports through ``progress(stage, done, total, info)``):
FEA cases (run or cached), the FEA-fitted law, the rig (database or simulator), the
quantities and their comparisons, figures, shape renders, ``index.html`` and ``report.json``.
Every source is optional: a missing one is stated in the page as "not available: reason".
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np

from validation.report import fea_source, model_source, paper, rig_source
from validation.report.curves import (
    Claim,
    Curve,
    Quantity,
    claim_comparisons,
    comparisons,
)

Progress = Callable[..., None]


def _quiet(stage: str, done: float, total: float | None = None, info: str = "") -> None:
    del stage, done, total, info


@dataclass(frozen=True)
class ReportOptions:
    """What to build. ``out_dir`` gets index.html, report.json, figures/ and cache/.

    rig_db / runs: a run database to read (all runs, or these ids); None: simulate.
    quick: only the axisymmetric FAE is solved; robot results come from the cache or, where
        none exists, the model stands in (stated in the page).
    solve_3d: also solve the 3D cases (``fae_3d``, ``robot_*``) that have no cached result.
        Off by default: on 2 cores they exceed the report's time and memory budget
        (docs/robot-fea.md); without it their cached results are used where they exist.
    fea, simulate_rig, renders: switch sources off (tests and previews).
    fea_results: results to use instead of running cases (tests), by case name.
    given_fea: ``pasoro fea run`` results given by ``--fea-results``
        (:func:`fea_source.given_results`), by case name: used for their case instead of
        the cache or a run (status ``given``, their folder as provenance).
    argv: the command line, for the page's "reproduce" section.
    """

    out_dir: Path
    rig_db: Path | None = None
    runs: tuple[int, ...] = ()
    quick: bool = False
    solve_3d: bool = False
    fea: bool = True
    simulate_rig: bool = True
    renders: bool = True
    fea_results: dict[str, fea_source.FeaResult] | None = None
    given_fea: dict[str, fea_source.FeaResult] | None = None
    argv: tuple[str, ...] = ()
    cases_dir: Path = fea_source.CASES_DIR


@dataclass
class ReportResult:
    """Paths written and the report's dict (the content of report.json)."""

    html: Path
    json: Path
    figures: list[Path]
    report: dict[str, Any] = field(default_factory=dict)


# -- FEA -----------------------------------------------------------------------------------


def gather_fea(opts: ReportOptions, progress: Progress) -> dict[str, fea_source.FeaResult]:
    """Every case of :data:`fea_source.CASE_NAMES`: given, run, cached, skipped or missing."""
    given = dict(opts.given_fea or {})
    if opts.fea_results is not None:
        return dict(opts.fea_results) | given
    cache = opts.out_dir / "cache"
    out: dict[str, fea_source.FeaResult] = {}
    names = fea_source.CASE_NAMES
    for k, name in enumerate(names):
        progress("fea", k, len(names), name)
        if name in given:  # --fea-results: instead of the cache or a run
            out[name] = given[name]
            continue
        if not opts.fea:
            out[name] = fea_source.FeaResult(name, "skipped", "FEA switched off")
            continue
        case = fea_source.shipped_case(name, opts.cases_dir)
        if case is None and name == "fae_axisym":
            case = fea_source.builtin_fae_axisym(cache)
        if case is None:
            out[name] = fea_source.FeaResult(
                name, "missing", f"validation/cases/{name}.toml is not shipped yet")
            continue
        run = name == "fae_axisym" or (opts.solve_3d and not opts.quick)

        def case_progress(stage: str, done: float, total: float | None = None,
                          info: str = "", _name: str = name) -> None:
            progress(f"fea {_name}: {stage}", done, total, info)

        out[name] = fea_source.run_or_load(case, cache, case_progress, run=run)
    progress("fea", len(names), len(names), "done")
    return out


def given_notes(fea: dict[str, fea_source.FeaResult]) -> list[str]:
    """The page's lines on the results of ``--fea-results``: which cases, from where, whether
    their case is the shipped one, and which are partial."""
    out = []
    for r in fea.values():
        if r.given:
            out.append(f"--fea-results: {r.name} is the given result in {r.provenance} (a "
                       f"pasoro fea run of {r.case_path}), not the cache or a run; "
                       f"{r.reason}.")
    return out


def _fea_label(r: fea_source.FeaResult, name: str | None = None) -> str:
    """``FEA (case)``; a given result says so (and whether its case differs), a partial one
    where it stopped. Results of the cache or a run keep their label."""
    name = name or r.name
    if not r.given:
        return f"FEA ({name})"
    what = "given, case differs from the shipped one" if r.case_match == "differs" else "given"
    label = f"FEA ({name}, {what})"
    if r.partial and r.last_pressure_kpa is not None:
        label += f", converged to {r.last_pressure_kpa:.3g} kPa"
    return label


def _fea_provenance(r: fea_source.FeaResult, what: str) -> str:
    """Where an FEA curve's numbers come from: the case file, or a given result's folder."""
    if not r.given:
        return f"{r.case_path}: {what}"
    partial = (f"; partial ({r.summary.get('status') or 'not converged'}): its "
               f"{len(r.summary.get('steps') or [])} converged steps" if r.partial else "")
    return (f"given result {r.provenance} (--fea-results; pasoro fea run of {r.case_path}; "
            f"{r.case_check}{partial}): {what}")


def _note_given(q: Quantity, r: fea_source.FeaResult) -> None:
    """A quantity's note on a given FEA result (once per case)."""
    if not r.given:
        return
    note = f"FEA {r.name}: the given result in {r.provenance} (--fea-results); {r.reason}."
    if note not in q.notes:
        q.notes.append(note)


def fit_fea_law(fea: dict[str, fea_source.FeaResult]) -> tuple[Any, dict | None, str]:
    """The law fitted to the FEA's dL(P) (fae_3d if available, else fae_axisym)."""
    from model.law import fit_law

    reasons = []
    for name in ("fae_3d", "fae_axisym"):
        r = fea.get(name)
        if r is None or not r.summary.get("steps"):
            reasons.append(f"{name}: {r.reason if r else 'not run'}")
            continue
        try:
            p, dl, how = fea_source.fae_elongation(r)
            fit = fit_law(p, dl, degree=2)
        except ValueError as exc:
            reasons.append(f"{name}: {exc}")
            continue
        c = fit.law.coefficients_mm
        info = {"degree": 2, "c0": c[0], "c1": c[1], "c2": c[2], "r_squared": fit.r_squared,
                "rms_mm": fit.rms_mm, "valid_kpa": [fit.law.min_pressure_kpa,
                                                     fit.law.max_pressure_kpa],
                "source": f"{name} ({how})" + (f", given result {r.provenance}" if r.given
                                                else ""), "case": name}
        return fit.law, info, ""
    return None, None, "; ".join(reasons) or "no FAE result"


# -- quantities ----------------------------------------------------------------------------


def _deg(values: np.ndarray) -> np.ndarray:
    return np.asarray(values, dtype=float)


def fae_quantity(fea: dict, law_fea: Any, law_info: dict | None, law_missing: str) -> Quantity:
    from model.parameters import PressureLaw

    q = Quantity("fae_elongation", "FAE elongation dL against pressure",
                 "pressure P (kPa)", "elongation dL (mm)")
    p, dl = model_source.elongation(PressureLaw())
    q.add(Curve("model_paper", "model, paper's law (dL(0) = 0)", p, dl,
                "model.law with the paper's coefficients, zero_offset=True "
                "(the printed 1.1636 mm at 0 kPa dropped)"))
    if law_fea is not None:
        p, dl = model_source.elongation(law_fea)
        q.add(Curve("model_fea", "model, FEA-fitted law", p, dl,
                    f"model.law.fit_law to {law_info['source']}", valid=tuple(
                        law_info["valid_kpa"])))
    else:
        q.missing["model_fea"] = law_missing
    r = fea.get("fae_3d") if law_info and law_info["case"] == "fae_3d" else fea.get("fae_axisym")
    try:
        if r is None or not r.summary.get("steps"):
            raise ValueError(r.reason if r else "not run")
        p, dl, how = fea_source.fae_elongation(r)
        label = _fea_label(r)
        if r.status == "failed":
            label += f", converged to {p[-1]:.3g} kPa"
            q.notes.append(f"The FEA stopped at {p[-1]:.3g} kPa: {r.reason}")
        _note_given(q, r)
        q.add(Curve("fea", label, p, dl, _fea_provenance(r, how), kind="points"))
        q.notes.append(f"FEA elongation: {how}.")
    except ValueError as exc:
        q.missing["fea"] = str(exc)
    pl = np.linspace(0.0, 45.0, 91)
    q.add(Curve("experiment", "paper's law as printed (experiment)", pl,
                paper.law_elongation_mm(pl), paper.LAW_PROVENANCE))
    q.notes.append("The paper's law is its fit of the measured FAE; the model drops its "
                   "1.1636 mm constant so an unpressurized FAE keeps its rest length.")
    return q


def _robot_fea_curves(fea: dict, name: str, groups: tuple[int, ...], series: str,
                      y: str) -> tuple[Curve | None, str]:
    r = fea.get(name)
    if r is None or not r.available:
        return None, (r.reason if r is not None else "not run") or r.status
    try:
        a = fea_source.robot_attitudes(r)
    except ValueError as exc:
        return None, str(exc)
    p = a["pressures_kpa"][:, groups[0] - 1]
    return Curve("fea", f"{_fea_label(r, name)}, {series}", np.r_[0.0, p],
                 np.r_[0.0 if y == "alpha_deg" else np.nan, a[y]],
                 _fea_provenance(r, "platform_moving pose"), series=series,
                 kind="points"), ""


def bending_quantities(fea: dict, law_fea: Any, rig_runs: list, quick: bool) -> list[Quantity]:
    from model.parameters import DEFAULT_PARAMETERS

    qa = Quantity("bending", "Fig. 19(a): bending angle alpha, one and two groups inflated",
                  "group pressure P (kPa)", "bending angle alpha (deg)")
    qt = Quantity("direction", "Fig. 19(a): bending direction theta, one and two groups",
                  "group pressure P (kPa)", "bending direction theta (deg)")
    qh = Quantity("hold_sweep", "Fig. 19(b): group 1 held, group 2 swept",
                  "group 2 pressure P2 (kPa)", "bending angle alpha (deg)")
    laws = [("model_paper", "model, paper's law", DEFAULT_PARAMETERS)]
    if law_fea is not None:
        laws.append(("model_fea", "model, FEA-fitted law", model_source.params_with(law_fea)))
    else:
        for q in (qa, qt, qh):
            q.missing["model_fea"] = "no FEA-fitted law"
    cases = {"one group": ("robot_one_group", (1,)), "two groups": ("robot_two_groups", (1, 2))}
    for series, (case, groups) in cases.items():
        for src, label, params in laws:
            b = model_source.bending(params, groups)
            prov = (f"model.chain.forward_chain, groups {groups} at P "
                    f"({'paper' if src == 'model_paper' else 'FEA-fitted'} law)")
            qa.add(Curve(src, f"{label}, {series}", b["pressure_kpa"], b["alpha_deg"], prov,
                         series=series))
            qt.add(Curve(src, f"{label}, {series}", b["pressure_kpa"][1:], b["theta_deg"][1:],
                         prov, series=series))
        for q, y in ((qa, "alpha_deg"), (qt, "theta_deg")):
            curve, why = _robot_fea_curves(fea, case, groups, series, y)
            if curve is not None:
                _note_given(q, fea[case])
            if curve is None:
                q.missing[f"fea ({series})"] = why + (
                    "; in --quick the model stands in for the robot FEA" if quick else "")
            q.add(curve)
    qa.claims = [
        Claim("paper: about 60 deg, one group", paper.CLAIM_PRESSURE_KPA, paper.ONE_GROUP_DEG,
              paper.ANGLE_PROVENANCE, "one group"),
        Claim("paper: 67 deg, two groups", paper.CLAIM_PRESSURE_KPA, paper.TWO_GROUPS_DEG,
              paper.ANGLE_PROVENANCE, "two groups")]
    qa.notes.append(
        f"The claims' pressure is not printed; they are placed at {paper.CLAIM_PRESSURE_KPA:g}"
        " kPa, the end of the robot cases. The closed-form model predicts the same angle for "
        "one and two groups (only theta differs); the paper measured 67 deg for two.")
    qt.notes.append("theta is undefined at alpha = 0 and is left out there.")
    for h in model_source.HOLD_KPA:
        series = f"group 1 held at {h:g} kPa"
        for src, label, params in laws:
            b = model_source.hold_sweep(params, h)
            qh.add(Curve(src, f"{label}, {series}", b["pressure_kpa"], b["alpha_deg"],
                         "model.chain.forward_chain", series=series))
    r = fea.get("robot_hold_sweep")
    try:
        if r is None or not r.available:
            raise ValueError((r.reason or r.status) if r is not None else "not run")
        for h, (x, alpha) in fea_source.hold_sweep_points(r, model_source.HOLD_KPA).items():
            series = f"group 1 held at {h:g} kPa"
            qh.add(Curve("fea", f"{_fea_label(r, 'robot_hold_sweep')}, {series}", x, alpha,
                         _fea_provenance(r, "platform_moving pose"), series=series,
                         kind="points"))
        _note_given(qh, r)
    except ValueError as exc:
        qh.missing["fea"] = str(exc)
    qh.notes.append(paper.HOLD_NOTE)
    for run in rig_runs:
        for series, (x, alpha, theta) in rig_source.bending_points(run).items():
            label = f"{_run_name(run)}, {series}"
            prov = f"{run.database} run {run.run_id} ({run.protocol}), point_done means"
            target = qh if "held" in series else qa
            target.add(Curve(run.source, label, x, alpha, prov, series=series, kind="points"))
            if target is qa:
                keep = alpha > 1.0  # theta is noise where the platform is straight
                if keep.any():
                    qt.add(Curve(run.source, label, x[keep], theta[keep], prov, series=series,
                                 kind="points"))
    return [qa, qt, qh]


def _run_name(run: Any) -> str:
    """``rig run N`` or ``simulated rig run N``: a simulated run never reads as experiment."""
    return f"{'simulated rig' if run.source == 'simulated_rig' else 'rig'} run {run.run_id}"


def force_quantities(fea: dict, law_fea: Any, rig_runs: list) -> list[Quantity]:
    from model.parameters import DEFAULT_PARAMETERS

    out = []
    laws = [("model_paper", "model, paper's law", DEFAULT_PARAMETERS)]
    if law_fea is not None:
        laws.append(("model_fea", "model, FEA-fitted law", model_source.params_with(law_fea)))
    figs = {15.0: "Figs. 21 and 23", 30.0: "Figs. 22 and 24"}
    for alpha in model_source.FIXTURE_ALPHA_DEG:
        q = Quantity(f"blocked_force_{alpha:g}",
                     f"{figs[alpha]}: blocked force at alpha = {alpha:g} deg",
                     "pressure increment dP (kPa)", "normal output force F1 (N)")
        runs = [(name, bent_by, on, ()) for name, (bent_by, on)
                in model_source.FORCE_SERIES.items()]
        runs += [(name, bent_by, (g,), held) for name, (bent_by, g, held)
                 in model_source.SEQUENTIAL_SERIES.items()]
        for series, bent_by, on, held in runs:
            for src, label, params in laws:
                try:
                    f = model_source.blocked_force(params, alpha, bent_by, on, held=held)
                except ValueError as exc:
                    q.missing[f"{src} ({series})"] = str(exc)
                    continue
                q.add(Curve(src, f"{label}, {series}", f["increment_kpa"], f["force_n"],
                            f"model.statics.load_for_increments (eqs. 20-23, eq. 26), base "
                            f"{f['base_kpa']:.3g} kPa, L = {f['length_mm']:.4g} mm",
                            series=series))
        if law_fea is None:
            q.missing["model_fea"] = "no FEA-fitted law"
        r = fea.get("robot_blocked_force")
        try:
            if r is None or not r.available:
                raise ValueError((r.reason or r.status) if r is not None else "not run")
            names = {(g, held): name for name, (_, g, held)
                     in model_source.SEQUENTIAL_SERIES.items()}
            names[(1, ())] = "bent by group 1, +group 1"
            found = fea_source.blocked_force_points(r, (alpha,))
            for (_, g, held), (x, f) in found.items():
                series = names.get((g, held), f"+group {g}")
                label = _fea_label(r, "robot_blocked_force")
                if not held:  # the base state (the free bend) starts the first group's sweep
                    x, f = np.r_[0.0, x], np.r_[0.0, f]
                q.add(Curve("fea", f"{label}, {series}", x, f,
                            _fea_provenance(r, "platform_moving reaction along its normal, "
                                            "less the base state's"),
                            series=series, kind="points"))
            _note_given(q, r)
            if not found:
                raise ValueError(f"no step with platform_moving at {alpha:g} deg")
        except ValueError as exc:
            q.missing["fea"] = str(exc)
        q.missing["experiment"] = paper.FORCE_NOTE
        q.notes.append("F1 of eq. (21) is the sum of dP_i (pi D^2/4) cos(alpha) (eq. (20)): "
                       "it depends on the increments and alpha only, so both laws give the "
                       "same force; they differ in the base pressure and L (see the provenance).")
        for run in rig_runs:
            for series, (fix_alpha, inc, force) in rig_source.blocked_force_points(run).items():
                if abs(fix_alpha - alpha) > 5.0:
                    continue
                q.add(Curve(run.source, f"{_run_name(run)}, {series}", inc, force,
                            f"{run.database} run {run.run_id} (blocked-force), sum of the three "
                            f"force sensors; fixture at {fix_alpha:.1f} deg", series=series,
                            kind="points"))
        out.append(q)
    return out


# -- assumptions ---------------------------------------------------------------------------


def assumptions() -> list[dict[str, str]]:
    """The model's documented assumptions and readings of the paper (its module docs)."""
    import inspect

    from model import kinematics, parameters, statics

    items = [("Robot parameters (model.parameters)", parameters),
             ("Kinematics and eq. (5) (model.kinematics)", kinematics),
             ("Statics readings of eqs. (19)-(26) (model.statics)", statics)]
    out = [{"title": t, "text": inspect.cleandoc(m.__doc__ or "")} for t, m in items]
    out.append({"title": "Report", "text": (
        "Claims of 60 and 67 deg are compared at 40 kPa (the paper prints no pressure). "
        "Blocked force: the fixture attitude is the one the 'bent by' groups reach at the "
        "fixture angle; the increments are added on the listed groups (eq. (26) solved as "
        "the 3x3 system of eqs. (20)-(23)). Metrics interpolate linearly on the common "
        "x-range of both curves and of their validity ranges; % of range is the RMSE over "
        "the reference's span on that range.")})
    return out


# -- the whole report ----------------------------------------------------------------------


def build_report(opts: ReportOptions, progress: Progress | None = None) -> ReportResult:
    """Build the report into ``opts.out_dir`` (see module doc)."""
    from validation.report import environment, figures, page, renders

    progress = progress or _quiet
    start = time.perf_counter()
    out = Path(opts.out_dir)
    (out / "figures").mkdir(parents=True, exist_ok=True)
    mode_notes: list[str] = []

    fea = gather_fea(opts, progress)
    law_fea, law_info, law_missing = fit_fea_law(fea)
    if opts.quick:
        mode_notes.append("--quick: only the axisymmetric FAE is solved; robot FEA results "
                          "come from the cache where one exists, else the model stands in "
                          "and the FEA curves are marked not available.")
    elif not opts.solve_3d:
        mode_notes.append("The 3D cases (fae_3d, robot_*) are not solved by default: on 2 "
                          "cores they exceed the report's budget (docs/robot-fea.md). Their "
                          "cached results are used where they exist; pass --solve-3d to run "
                          "them.")
    mode_notes += given_notes(fea)

    rig_runs: list = []
    if opts.rig_db is not None:
        rig_runs = rig_source.read_runs(opts.rig_db, list(opts.runs) or None)
        sims = sum(r.source == "simulated_rig" for r in rig_runs)
        rig = {"description": f"Experiment: rig runs read from {opts.rig_db} (read-only)"
               + (f"; {sims} of them made on the simulator (their note says so), labelled "
                  "'simulated rig'." if sims else "."),
               "runs": [r.as_dict() for r in rig_runs]}
    elif opts.simulate_rig:
        from model.parameters import DEFAULT_PARAMETERS

        try:
            rig_runs, table = rig_source.simulated_runs(out / "cache" / "simulated-rig",
                                                        DEFAULT_PARAMETERS, progress, fea=fea)
            rig = {"description": "No --rig-db: a short protocol ran on the simulator "
                   f"(hardware.simulator over a pty); response table: {table}. Labelled "
                   "'simulated rig', it is not an experiment.",
                   "runs": [r.as_dict() for r in rig_runs]}
        except (RuntimeError, ValueError, OSError) as exc:
            rig = {"description": f"simulated rig: not available: {exc}", "runs": []}
    else:
        rig = {"description": "rig: not available: no --rig-db and the simulator is off",
               "runs": []}

    progress("quantities", 0, 3, "")
    quantities = [fae_quantity(fea, law_fea, law_info, law_missing)]
    quantities += bending_quantities(fea, law_fea, rig_runs, opts.quick)
    quantities += force_quantities(fea, law_fea, rig_runs)
    for q in quantities:
        q.comparisons = comparisons(q) + claim_comparisons(q)
    progress("quantities", 3, 3, "")

    figs: dict[str, Path | None] = {}
    for k, q in enumerate(quantities):
        progress("figures", k, len(quantities), q.key)
        figs[q.key] = figures.plot_quantity(q, out / "figures" / f"{q.key}.png")
    progress("figures", len(quantities), len(quantities), "done")

    shots: list[dict[str, Any]] = []
    if opts.renders:
        progress("renders", 0, 3, "FAE")
        fae = fea.get("fae_3d") if fea.get("fae_3d") and fea["fae_3d"].available \
            else fea.get("fae_axisym")
        png, why = renders.deformed(fae.out_dir if fae and fae.summary.get("steps") else None,
                                    out / "figures" / "render_fae.png",
                                    3 if fae and fae.name == "fae_3d" else 2)
        shots.append({"title": "Deformed FAE (FEA, last step)", "png": png and str(png),
                      "reason": why or "", "caption": f"{fae.name if fae else ''}: colored by "
                      "von Mises stress (MPa); (r, z) section for the axisymmetric case"
                      + (f"; last converged step at {fae.last_pressure_kpa:.3g} kPa"
                         if fae and fae.last_pressure_kpa is not None else "")})
        progress("renders", 1, 3, "robot")
        robot = next((fea[n] for n in ("robot_one_group", "robot_two_groups")
                      if fea.get(n) and fea[n].available), None)
        png, why = renders.deformed(robot.out_dir if robot else None,
                                    out / "figures" / "render_robot.png", 3)
        if robot is None:
            why = "no robot FEA result (the robot cases are not shipped or not run)"
        shots.append({"title": "Deformed robot (FEA, last step)", "png": png and str(png),
                      "reason": why or "", "caption": (robot.name if robot else "") + (
                          f" (given result {robot.provenance})" if robot and robot.given
                          else "")})
        progress("renders", 2, 3, "molds")
        png, why, info = renders.mold_set(out / "figures" / "render_molds.png")
        shots.append({"title": "Mold set of one FAE (exploded)", "png": png and str(png),
                      "reason": why or "", "caption": "geometry.mold.build_for(default "
                      "geometry, 'fae'): printed halves and base, wax cores", "info": info})
        progress("renders", 3, 3, "done")

    fea_rows = [r.as_dict() for r in fea.values()]
    report: dict[str, Any] = {
        "generated_utc": datetime.now(UTC).isoformat(timespec="seconds"),
        "mode": "quick" if opts.quick else "full",
        "mode_notes": mode_notes,
        "fea": fea_rows,
        "fea_law": law_info,
        "fea_law_missing": law_missing,
        "rig": rig,
        "quantities": [q.as_dict() for q in quantities],
        "renders": shots,
        "assumptions": assumptions(),
        "versions": environment.versions(),
        "commands": environment.commands(list(opts.argv), fea_rows),
        "paper_law_mm": list(paper.LAW_COEFFICIENTS_MM),
    }
    report["wall_s"] = time.perf_counter() - start
    progress("page", 0, 1, "index.html")
    html_path = page.render_page(report, figs, out / "index.html")
    json_path = out / "report.json"
    json_path.write_text(json.dumps(_clean(report), indent=1, allow_nan=False))
    progress("page", 1, 1, "done")
    return ReportResult(html_path, json_path, [p for p in figs.values() if p], report)


def _clean(value: Any) -> Any:
    """Strict JSON: NaN and inf become null, numpy values become Python ones."""
    if isinstance(value, dict):
        return {str(k): _clean(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_clean(v) for v in value]
    if isinstance(value, np.ndarray):
        return _clean(value.tolist())
    if isinstance(value, np.generic):
        return _clean(value.item())
    if isinstance(value, float) and not np.isfinite(value):
        return None
    if isinstance(value, Path):
        return str(value)
    return value
