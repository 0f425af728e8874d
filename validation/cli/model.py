"""``pasoro model ...``: the edge of the ``model`` package.

Units at this edge: lengths mm, pressures kPa, angles degrees, forces N, moments N*mm. Flags
become a spec of :mod:`model.spec` (the one place kPa/deg become MPa/rad); the core is called
in MPa and rad, and results are reported in the edge's units. Handlers import matplotlib
lazily (through ``model.workspace``) so ``pasoro --help`` stays fast.
"""

from __future__ import annotations

import argparse
import csv
import math
import time
from typing import Any

import numpy as np

from model import benchmark, chain, kinematics, law, statics, workspace
from model import spec as ms
from model.parameters import DEFAULT_PARAMETERS, KPA_PER_MPA
from validation.edge import errors, files
from validation.edge.progress import ProgressRenderer

#: Grids at least this large (samples) show progress on stderr.
PROGRESS_MIN_SAMPLES = 100_000

def _spec(model: type, args: argparse.Namespace, **extra: Any) -> Any:
    """The spec ``model`` from the parsed flags (only the fields it has)."""
    data = {k: v for k, v in vars(args).items() if k in model.model_fields and v is not None}
    data |= {k: v for k, v in extra.items() if v is not None}
    law_csv = data.get("law_csv")
    if law_csv is not None and "law_table" in model.model_fields:
        data["law_table"] = _law_table("--law-csv", law_csv)
    return errors.validate(model, data, aliases=ms.flag_aliases(model))


def read_law_rows(flag: str, path: str) -> list[list[str]]:
    """The non-empty CSV rows of a law file, header (``pressure...``) removed."""
    text = files.read_text(flag, path)
    rows = [r for r in csv.reader(text.splitlines()) if r and any(c.strip() for c in r)]
    if rows and rows[0][0].strip().lower().startswith("pressure"):
        rows = rows[1:]
    return rows


def _law_table(flag: str, path: str) -> ms.LawTable:
    rows = read_law_rows(flag, path)
    try:
        return errors.validate(ms.LawTable, {"rows": rows})
    except ValueError as exc:
        reason = str(exc).split("is not allowed: ", 1)[-1]
        raise ValueError(f"{flag} = {path!r} is not allowed: {reason}") from None


def _attitude_dict(theta: float, alpha: float, length: float, defined: bool) -> dict:
    return {"theta_deg": math.degrees(float(theta)), "alpha_deg": math.degrees(float(alpha)),
            "length_mm": float(length), "theta_defined": bool(defined)}


def _cmd_attitude(args: argparse.Namespace) -> dict:
    flags = _spec(ms.AttitudeFlags, args)
    radius = flags.radius()
    att = kinematics.attitude_from_lengths(np.array(flags.lengths_mm), radius)
    return _attitude_dict(*att) | {"radius_mm": radius}


def _cmd_lengths(args: argparse.Namespace) -> dict:
    flags = _spec(ms.LengthsFlags, args)
    radius = flags.radius()
    lengths = kinematics.lengths_from_attitude(flags.theta_rad, flags.alpha_rad, flags.length_mm,
                                               radius)
    return {"lengths_mm": lengths, "all_positive": bool((lengths > 0).all()), "radius_mm": radius}


def _cmd_forward(args: argparse.Namespace) -> dict:
    flags = _spec(ms.ForwardFlags, args)
    params = flags.parameters()
    flags.check_pressures(params)
    r = chain.forward(flags.pressures_mpa, params)
    return {
        "pressures_kpa": np.array(flags.pressures_kpa),
        "lengths_mm": r.lengths_mm,
        "elongations_mm": r.elongations_mm,
        **_attitude_dict(r.theta_rad, r.alpha_rad, r.length_mm, r.theta_defined),
        "position_mm": r.position_mm,
        "rotation": r.rotation,
    }


def _cmd_inverse(args: argparse.Namespace) -> dict:
    flags = _spec(ms.InverseFlags, args)
    params = flags.parameters()
    target = flags.target()
    if isinstance(target, np.ndarray):
        flags.check_position(target, params)
        att, r = chain.inverse_chain_from_position(target, params)
        shown = _attitude_dict(*att)
    else:
        theta, alpha, length = target
        r = chain.inverse(theta, alpha, length, params)
        shown = _attitude_dict(theta, alpha, length, alpha > 0)
    return {
        "pressures_kpa": r.pressures_kpa,
        "feasible": bool(r.feasible),
        "reasons": r.reasons,
        "lengths_mm": r.lengths_mm,
        "elongations_mm": r.elongations_mm,
        "target": shown,
    }


def _cmd_force(args: argparse.Namespace) -> dict:
    flags = _spec(ms.ForceFlags, args)
    params = flags.parameters()
    direction = flags.direction()
    theta, alpha = flags.theta_rad, flags.alpha_rad
    length = flags.length(params)
    if direction == "increments":
        load = statics.load_for_increments(theta, alpha, length, flags.increments_mpa, params)
    else:
        load = statics.increments_for_load(theta, alpha, length, flags.force_n,
                                           flags.moment_nmm or 0.0, params)
    increments_kpa = load.increments_mpa * KPA_PER_MPA
    base = chain.inverse(theta, alpha, length, params)
    total = base.pressures_kpa + increments_kpa
    lo, hi = params.law.min_pressure_kpa, params.law.max_pressure_kpa
    return {
        "increments_kpa": increments_kpa,
        "base_pressures_kpa": base.pressures_kpa,
        "base_feasible": bool(base.feasible),
        "base_reasons": base.reasons,
        "total_pressures_kpa": total,
        "total_in_law_range": bool(np.all((total >= lo) & (total <= hi))),
        "force_n": float(load.force_n),
        "moment_nmm": float(load.moment_nmm),
        "out_of_plane_moment_nmm": float(load.out_of_plane_moment_nmm),
        "group_forces_n": load.group_normal_n,
        "group_tangential_forces_n": load.group_tangential_n,
        "group_moments_nmm": load.group_moment_nmm,
        "theta_deg": math.degrees(theta),
        "alpha_deg": math.degrees(alpha),
        "length_mm": length,
    }


def _png_flag(value: str) -> str:
    """--png: a .png file name in an existing, writable folder (no folder is created)."""
    path = files.output_file("--png", value, suffix=".png")
    if not path.parent.is_dir():
        raise ValueError(f"--png = {value!r} is not allowed: need a .png file name in an "
                         "existing folder")
    return str(path)


def _cmd_workspace(args: argparse.Namespace) -> dict:
    flags = _spec(ms.WorkspaceFlags, args)
    params = flags.parameters()
    png = _png_flag(flags.png) if flags.png is not None else None
    n = flags.samples
    total = n**3
    with ProgressRenderer(enabled=total >= PROGRESS_MIN_SAMPLES) as progress:
        start = time.monotonic()

        def with_rate(stage: str, done: float, total: float | None = None, info: str = "") -> None:
            elapsed = time.monotonic() - start
            rate = f"{done / elapsed:,.0f} samples/s" if elapsed > 0 else "- samples/s"
            progress(stage, done, total, rate)

        out = workspace.scan_workspace(n, params, progress=with_rate)
    if png is not None:
        drawn = workspace.plot_sample(n, params)
        out["png"] = str(workspace.plot_workspace(drawn, png, total_samples=total))
        out["plotted_samples"] = int(drawn.alpha_rad.size)
    return out


def _cmd_law(args: argparse.Namespace) -> dict:
    flags = _spec(ms.LawFlags, args)
    mode = flags.mode()
    the_law = DEFAULT_PARAMETERS.law
    out: dict = {}
    if mode == "csv":
        table = _law_table("--csv", flags.csv)
        try:
            fit = table.fit(flags.degree)
        except ValueError as exc:
            raise ValueError(f"--csv = {flags.csv!r}: {exc}") from exc
        the_law = fit.law
        out |= {"r_squared": fit.r_squared, "rms_mm": fit.rms_mm,
                "residuals_mm": fit.residuals_mm, "points": int(fit.residuals_mm.size)}
    elif mode == "pressure-kpa":
        law.check_pressures("--pressure-kpa", flags.pressure_kpa, the_law)
        out |= {"pressure_kpa": flags.pressure_kpa,
                "elongation_mm": float(law.elongation(the_law, flags.pressure_mpa))}
    else:
        e = flags.elongation_mm
        lo, hi = law.elongation_range_mm(the_law)
        if not lo <= e <= hi:
            raise ValueError(f"--elongation-mm = {e:g} is not allowed: must be in "
                             f"[{lo:g}, {hi:.4g}] mm, the law's range")
        out |= {"elongation_mm": e,
                "pressure_kpa": float(law.pressure(the_law, e)) * KPA_PER_MPA}
    return {
        "coefficients_mm": the_law.coefficients_mm,
        "min_pressure_kpa": the_law.min_pressure_kpa,
        "max_pressure_kpa": the_law.max_pressure_kpa,
        "zero_offset": the_law.zero_offset,
        "elongation_range_mm": law.elongation_range_mm(the_law),
    } | out


def _cmd_bench(args: argparse.Namespace) -> dict:
    flags = _spec(ms.BenchFlags, args)
    with ProgressRenderer() as progress:
        return benchmark.run(size=flags.size, progress=progress)


def _add_robot_flags(p: argparse.ArgumentParser, rest: bool = True, diameter: bool = False) -> None:
    d = DEFAULT_PARAMETERS
    if rest:  # every command that uses the law
        p.add_argument("--law-csv", help="replace the paper's law by a fit to this CSV of "
                       "pressure_kpa,elongation_mm rows (FEA or rig data)")
        p.add_argument("--law-degree", type=int, default=None,
                       help="polynomial degree of the --law-csv fit (1..6, default 2; only "
                       "with --law-csv)")
    p.add_argument("--radius-mm", type=float, default=None,
                   help=f"R, radius of the FAE circle in mm (default {d.radius_mm:g})")
    if rest:
        p.add_argument("--rest-length-mm", type=float, default=None,
                       help=f"FAE length at 0 kPa in mm (default {d.fae_rest_length_mm:g})")
    if diameter:
        p.add_argument("--diameter-mm", type=float, default=None,
                       help=f"D, FAE cavity diameter in mm (default {d.fae_diameter_mm:g})")


def register(group: argparse._SubParsersAction, common: argparse.ArgumentParser) -> None:
    """Add this package's sub-commands to ``group`` (each with ``parents=[common]``)."""

    def add(name: str, help_text: str, handler) -> argparse.ArgumentParser:
        p = group.add_parser(name, parents=[common], help=help_text, description=help_text)
        p.set_defaults(handler=handler)
        return p

    p = add("attitude", "attitude (theta, alpha in deg; L in mm) from FAE lengths, inverse of "
            "eqs. (1)-(3)", _cmd_attitude)
    p.add_argument("--lengths-mm", required=True, help="L1,L2,L3 in mm (FAE 1, 2, 3)")
    _add_robot_flags(p, rest=False)

    p = add("lengths", "FAE lengths L1,L2,L3 (mm) from an attitude, eqs. (1)-(3)", _cmd_lengths)
    p.add_argument("--theta-deg", type=float, required=True, help="bending direction in deg")
    p.add_argument("--alpha-deg", type=float, required=True, help="bending angle in deg, >= 0")
    p.add_argument("--length-mm", type=float, required=True, help="central length L in mm")
    _add_robot_flags(p, rest=False)

    top = DEFAULT_PARAMETERS.law.max_pressure_kpa
    p = add("forward", "group pressures (kPa) -> lengths, attitude (deg), platform pose (mm)",
            _cmd_forward)
    p.add_argument("--pressures-kpa", required=True,
                   help=f"P1,P2,P3 in kPa, each in the law's range [0, {top:.2f}] kPa")
    _add_robot_flags(p)

    p = add("inverse", "target attitude (deg, mm) or platform position (mm) -> pressures (kPa) "
            "with feasibility; never clamps", _cmd_inverse)
    p.add_argument("--theta-deg", type=float, help="bending direction in deg")
    p.add_argument("--alpha-deg", type=float, help="bending angle in deg, >= 0")
    p.add_argument("--length-mm", type=float, help="central length L in mm")
    p.add_argument("--position-mm", help="X,Y,Z target platform centre in mm (instead)")
    _add_robot_flags(p)

    p = add("force", "statics, eqs. (20)-(26): pressure increments (kPa) -> output force (N) "
            "and moment (N*mm), or required force/moment -> increments", _cmd_force)
    p.add_argument("--theta-deg", type=float, default=0.0, help="bending direction in deg "
                   "(default 0)")
    p.add_argument("--alpha-deg", type=float, required=True,
                   help=f"fixed bending angle in deg, in {ms.FORCE_ALPHA_DEG.text()} (both "
                   "directions)")
    p.add_argument("--length-mm", type=float, default=None,
                   help="central length L in mm (default: the L at which the shortest FAE is "
                   "at the law's lowest pressure, as when one or two groups bend the robot)")
    p.add_argument("--increments-kpa", help="dP1,dP2,dP3 in kPa -> output force")
    p.add_argument("--force-n", type=float, help="required output force F1 in N -> increments")
    p.add_argument("--moment-nmm", type=float, help="required output moment M in N*mm "
                   "(with --force-n; default 0)")
    _add_robot_flags(p, diameter=True)

    p = add("workspace", "sample the pressure box; reachable attitudes (deg) and positions (mm)",
            _cmd_workspace)
    p.add_argument("--samples", type=int, default=21,
                   help=f"pressures per group (N^3 samples), 2..{workspace.MAX_SAMPLES_PER_GROUP}")
    p.add_argument("--png", help="write a PNG plot to this file")
    _add_robot_flags(p)

    p = add("law", "pressure law dL(P) (kPa -> mm): evaluate, invert, or fit from a CSV",
            _cmd_law)
    p.add_argument("--pressure-kpa", type=float, help="evaluate dL (mm) at this pressure (kPa)")
    p.add_argument("--elongation-mm", type=float, help="pressure (kPa) for this elongation (mm)")
    p.add_argument("--csv", help="fit a law to a CSV of pressure_kpa,elongation_mm rows")
    p.add_argument("--degree", type=int, default=2, help="polynomial degree of the fit (1..6)")

    p = add("bench", "benchmark: vectorized forward/inverse chain (poses/s) vs a Python loop",
            _cmd_bench)
    p.add_argument("--size", type=int, default=1_000_000, help="poses per vectorized run")


__all__ = ["read_law_rows", "register"]
