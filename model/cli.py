"""``pasoro model ...``: the command group owned by ``model``.

Units at this edge: lengths mm, pressures kPa, angles degrees, forces N, moments N*mm.
Handlers import matplotlib lazily so ``pasoro --help`` stays fast.
"""

from __future__ import annotations

import argparse
import csv
import math
from pathlib import Path

import numpy as np

from model import chain, kinematics, law, statics, workspace
from model.parameters import DEFAULT_PARAMETERS, PressureLaw, RobotParameters

_KPA_TO_MPA = 1e-3


def parse_triplet(flag: str, text: str) -> np.ndarray:
    """``"a,b,c"`` -> three finite floats (groups 1, 2, 3); else ``ValueError`` naming ``flag``."""
    parts = [p.strip() for p in str(text).split(",")]
    try:
        values = [float(p) for p in parts]
    except ValueError:
        values = []
    if len(parts) != 3 or len(values) != 3 or not all(math.isfinite(v) for v in values):
        raise ValueError(
            f"{flag} = {text!r} is not allowed: need exactly 3 finite comma-separated "
            "numbers, one per group 1,2,3 (e.g. 40,0,0)"
        )
    return np.array(values)


def finite(flag: str, value: float | None, low: float | None = None, high: float | None = None,
           unit: str = "", low_open: bool = False, high_open: bool = False) -> float | None:
    """A finite scalar flag inside optional bounds, else a ``ValueError`` naming ``flag``."""
    if value is None:
        return None
    too_low = low is not None and (value <= low if low_open else value < low)
    too_high = high is not None and (value >= high if high_open else value > high)
    if not math.isfinite(value) or too_low or too_high:
        lo = "-inf" if low is None else f"{low:g}"
        hi = "inf" if high is None else f"{high:g}"
        interval = ("(" if low_open or low is None else "[") + f"{lo}, {hi}" + (
            ")" if high_open or high is None else "]")
        raise ValueError(f"{flag} = {value} is not allowed: must be finite, in {interval} {unit}"
                         .rstrip())
    return value


def _radius(args: argparse.Namespace) -> float:
    """--radius-mm alone (kinematics needs no other parameter)."""
    radius = finite("--radius-mm", args.radius_mm, 0.0, None, "mm", True)
    return DEFAULT_PARAMETERS.radius_mm if radius is None else radius


def _params(args: argparse.Namespace) -> RobotParameters:
    """Robot parameters from the common flags, each checked with its flag name."""
    d = DEFAULT_PARAMETERS
    radius = finite("--radius-mm", getattr(args, "radius_mm", None), 0.0, None, "mm", True)
    rest = finite("--rest-length-mm", getattr(args, "rest_length_mm", None), 0.0, None, "mm",
                  True)
    diameter = finite("--diameter-mm", getattr(args, "diameter_mm", None), 0.0, None, "mm", True)
    the_law = d.law
    if getattr(args, "law_csv", None) is not None:
        the_law = _fit_from_csv(args.law_csv, args.law_degree, "--law-csv", "--law-degree").law
    return RobotParameters(
        radius_mm=d.radius_mm if radius is None else radius,
        fae_rest_length_mm=d.fae_rest_length_mm if rest is None else rest,
        faus_per_fae=d.faus_per_fae,
        fae_diameter_mm=d.fae_diameter_mm if diameter is None else diameter,
        law=the_law,
    )


def _add_robot_flags(p: argparse.ArgumentParser, rest: bool = True, diameter: bool = False) -> None:
    d = DEFAULT_PARAMETERS
    if rest:  # every command that uses the law
        p.add_argument("--law-csv", help="replace the paper's law by a fit to this CSV of "
                       "pressure_kpa,elongation_mm rows (FEA or rig data)")
        p.add_argument("--law-degree", type=int, default=2,
                       help="polynomial degree of the --law-csv fit (1..6, default 2)")
    p.add_argument("--radius-mm", type=float, default=None,
                   help=f"R, radius of the FAE circle in mm (default {d.radius_mm:g})")
    if rest:
        p.add_argument("--rest-length-mm", type=float, default=None,
                       help=f"FAE length at 0 kPa in mm (default {d.fae_rest_length_mm:g})")
    if diameter:
        p.add_argument("--diameter-mm", type=float, default=None,
                       help=f"D, FAE cavity diameter in mm (default {d.fae_diameter_mm:g})")


def _attitude_dict(theta: float, alpha: float, length: float, defined: bool) -> dict:
    return {"theta_deg": math.degrees(float(theta)), "alpha_deg": math.degrees(float(alpha)),
            "length_mm": float(length), "theta_defined": bool(defined)}


def _cmd_attitude(args: argparse.Namespace) -> dict:
    lengths = parse_triplet("--lengths-mm", args.lengths_mm)
    if (lengths <= 0).any():
        raise ValueError(f"--lengths-mm = {args.lengths_mm!r} is not allowed: each must be > 0 mm")
    radius = _radius(args)
    att = kinematics.attitude_from_lengths(lengths, radius)
    return _attitude_dict(*att) | {"radius_mm": radius}


def _cmd_lengths(args: argparse.Namespace) -> dict:
    theta = finite("--theta-deg", args.theta_deg, unit="deg")
    alpha = finite("--alpha-deg", args.alpha_deg, 0.0, 360.0, "deg", high_open=True)
    length = finite("--length-mm", args.length_mm, 0.0, None, "mm", low_open=True)
    radius = _radius(args)
    lengths = kinematics.lengths_from_attitude(
        math.radians(theta), math.radians(alpha), length, radius
    )
    return {"lengths_mm": lengths, "all_positive": bool((lengths > 0).all()), "radius_mm": radius}


def _cmd_forward(args: argparse.Namespace) -> dict:
    pressures = parse_triplet("--pressures-kpa", args.pressures_kpa)
    params = _params(args)
    law.check_pressures("--pressures-kpa", pressures, params.law)
    r = chain.forward_chain(pressures, params)
    return {
        "pressures_kpa": pressures,
        "lengths_mm": r.lengths_mm,
        "elongations_mm": r.elongations_mm,
        **_attitude_dict(r.theta_rad, r.alpha_rad, r.length_mm, r.theta_defined),
        "position_mm": r.position_mm,
        "rotation": r.rotation,
    }


def _cmd_inverse(args: argparse.Namespace) -> dict:
    params = _params(args)
    if args.position_mm is not None:
        if any(v is not None for v in (args.theta_deg, args.alpha_deg, args.length_mm)):
            raise ValueError("--position-mm is not allowed together with --theta-deg, "
                             "--alpha-deg or --length-mm: give one target")
        position = parse_triplet("--position-mm", args.position_mm)
        if position[0] == position[1] == 0.0 and position[2] <= 0.0:
            raise ValueError(f"--position-mm = {args.position_mm!r} is not allowed: on the axis "
                             "the target needs z > 0 mm (no arc of < 360 deg ends there)")
        att, r = chain.inverse_chain_from_position(position, params)
        target = _attitude_dict(*att)
    else:
        missing = [f for f, v in (("--theta-deg", args.theta_deg), ("--alpha-deg", args.alpha_deg),
                                  ("--length-mm", args.length_mm)) if v is None]
        if missing:
            raise ValueError(f"{', '.join(missing)} missing: give --theta-deg, --alpha-deg and "
                             "--length-mm, or --position-mm X,Y,Z")
        theta = finite("--theta-deg", args.theta_deg, unit="deg")
        alpha = finite("--alpha-deg", args.alpha_deg, 0.0, 360.0, "deg", high_open=True)
        length = finite("--length-mm", args.length_mm, 0.0, None, "mm", low_open=True)
        r = chain.inverse_chain(math.radians(theta), math.radians(alpha), length, params)
        target = _attitude_dict(math.radians(theta), math.radians(alpha), length, alpha > 0)
    return {
        "pressures_kpa": r.pressures_kpa,
        "feasible": bool(r.feasible),
        "reasons": r.reasons,
        "lengths_mm": r.lengths_mm,
        "elongations_mm": r.elongations_mm,
        "target": target,
    }


def _cmd_force(args: argparse.Namespace) -> dict:
    params = _params(args)
    theta = math.radians(finite("--theta-deg", args.theta_deg, unit="deg"))
    length = finite("--length-mm", args.length_mm, 0.0, None, "mm", low_open=True)
    if args.increments_kpa is not None:
        if args.force_n is not None or args.moment_nmm is not None:
            raise ValueError("--increments-kpa is not allowed together with --force-n or "
                             "--moment-nmm: give one direction")
        alpha = math.radians(finite("--alpha-deg", args.alpha_deg, 0.0, 180.0, "deg",
                                    high_open=True))
        dp_kpa = parse_triplet("--increments-kpa", args.increments_kpa)
        length = _force_length(theta, alpha, length, params)
        load = statics.load_for_increments(theta, alpha, length, dp_kpa * _KPA_TO_MPA, params)
    elif args.force_n is not None:
        alpha = math.radians(finite("--alpha-deg", args.alpha_deg, 0.0, 90.0, "deg",
                                    high_open=True))
        force = finite("--force-n", args.force_n, unit="N")
        moment = finite("--moment-nmm", args.moment_nmm, unit="N*mm") or 0.0
        length = _force_length(theta, alpha, length, params)
        load = statics.increments_for_load(theta, alpha, length, force, moment, params)
    else:
        raise ValueError("--increments-kpa or --force-n missing: give increments "
                         "(-> output force) or a required force (-> increments)")
    increments_kpa = load.increments_mpa / _KPA_TO_MPA
    base = chain.inverse_chain(theta, alpha, length, params)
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


def _force_length(theta: float, alpha: float, length: float | None,
                  params: RobotParameters) -> float:
    """--length-mm, or by default the L whose shortest FAE is un-pressurized."""
    if length is not None:
        return length
    return float(chain.length_at_lowest_pressure(theta, alpha, params))


def _cmd_workspace(args: argparse.Namespace) -> dict:
    params = _params(args)
    if not 2 <= args.samples <= workspace.MAX_SAMPLES_PER_GROUP:
        raise ValueError(f"--samples = {args.samples} is not allowed: integer in "
                         f"[2, {workspace.MAX_SAMPLES_PER_GROUP}]")
    if args.png is not None:
        png = Path(args.png)
        if png.suffix.lower() != ".png" or not png.parent.exists():
            raise ValueError(f"--png = {args.png!r} is not allowed: need a .png file name in an "
                             "existing folder")
    ws = workspace.sample_workspace(args.samples, params)
    out = workspace.summarize(ws)
    if args.png is not None:
        out["png"] = str(workspace.plot_workspace(ws, args.png))
    return out


def read_law_csv(path: str, flag: str = "--csv") -> tuple[np.ndarray, np.ndarray]:
    """(pressure_kpa, elongation_mm) columns of a CSV; header row optional."""
    file = Path(path)
    if not file.is_file():
        raise ValueError(f"{flag} = {path!r} is not allowed: no such file")
    rows = [r for r in csv.reader(file.read_text().splitlines()) if r and any(c.strip() for c in r)]
    if rows and rows[0][0].strip().lower().startswith("pressure"):
        rows = rows[1:]
    try:
        data = np.array([[float(r[0]), float(r[1])] for r in rows])
    except (ValueError, IndexError) as exc:
        raise ValueError(f"{flag} = {path!r} is not allowed: need rows 'pressure_kpa,"
                         f"elongation_mm' of numbers ({exc})") from exc
    if data.shape[0] == 0:
        raise ValueError(f"{flag} = {path!r} is not allowed: no data rows")
    return data[:, 0], data[:, 1]


def _fit_from_csv(path: str, degree: int, csv_flag: str, degree_flag: str) -> law.LawFit:
    if not 1 <= degree <= 6:
        raise ValueError(f"{degree_flag} = {degree} is not allowed: integer in [1, 6]")
    p, e = read_law_csv(path, csv_flag)
    try:
        return law.fit_law(p, e, degree)
    except ValueError as exc:
        raise ValueError(f"{csv_flag} = {path!r}: {exc}") from exc


def _cmd_law(args: argparse.Namespace) -> dict:
    given = [f for f, v in (("--pressure-kpa", args.pressure_kpa),
                            ("--elongation-mm", args.elongation_mm), ("--csv", args.csv))
             if v is not None]
    if len(given) != 1:
        raise ValueError(f"{' and '.join(given) or 'no option'} given: need exactly one of "
                         "--pressure-kpa, --elongation-mm, --csv")
    the_law: PressureLaw = DEFAULT_PARAMETERS.law
    out: dict = {}
    if args.csv is not None:
        fit = _fit_from_csv(args.csv, args.degree, "--csv", "--degree")
        the_law = fit.law
        out |= {"r_squared": fit.r_squared, "rms_mm": fit.rms_mm,
                "residuals_mm": fit.residuals_mm, "points": int(fit.residuals_mm.size)}
    elif args.pressure_kpa is not None:
        p = finite("--pressure-kpa", args.pressure_kpa, unit="kPa")
        law.check_pressures("--pressure-kpa", p, the_law)
        out |= {"pressure_kpa": p, "elongation_mm": float(law.elongation_mm(the_law, p))}
    else:
        e = finite("--elongation-mm", args.elongation_mm, unit="mm")
        lo, hi = law.elongation_range_mm(the_law)
        if not lo <= e <= hi:
            raise ValueError(f"--elongation-mm = {e:g} is not allowed: must be in "
                             f"[{lo:g}, {hi:.4g}] mm, the law's range")
        out |= {"elongation_mm": e, "pressure_kpa": float(law.pressure_kpa(the_law, e))}
    return {
        "coefficients_mm": the_law.coefficients_mm,
        "min_pressure_kpa": the_law.min_pressure_kpa,
        "max_pressure_kpa": the_law.max_pressure_kpa,
        "zero_offset": the_law.zero_offset,
        "elongation_range_mm": law.elongation_range_mm(the_law),
    } | out


def _cmd_bench(args: argparse.Namespace) -> dict:
    from model import benchmark

    if not 10_000 <= args.size <= 20_000_000:
        raise ValueError(f"--size = {args.size} is not allowed: integer in [10000, 20000000]")
    return benchmark.run(size=args.size)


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

    p = add("forward", "group pressures (kPa) -> lengths, attitude (deg), platform pose (mm)",
            _cmd_forward)
    p.add_argument("--pressures-kpa", required=True,
                   help="P1,P2,P3 in kPa, each in the law's range [0, 66.64] kPa")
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
                   help="fixed bending angle in deg; < 90 for --force-n")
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
