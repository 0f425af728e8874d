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
from model.parameters import (
    DEFAULT_PARAMETERS,
    PressureLaw,
    RobotParameters,
    max_fae_diameter_mm,
)

_KPA_TO_MPA = 1e-3

#: Magnitude limits of the flags. Far beyond any robot of this kind, they keep every product
#: of the chains (R * alpha, dP * area, ...) well inside float range: no overflow, no inf.
MIN_LENGTH_MM, MAX_LENGTH_MM = 1e-3, 1e4
MAX_ABS_THETA_DEG = 360.0
MAX_ABS_INCREMENT_KPA = 1e4
MAX_ABS_FORCE_N = 1e6
MAX_ABS_MOMENT_NMM = 1e9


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


def length_flag(flag: str, value: float | None) -> float | None:
    """A length flag (mm): finite, in [MIN_LENGTH_MM, MAX_LENGTH_MM]."""
    return finite(flag, value, MIN_LENGTH_MM, MAX_LENGTH_MM, "mm")


def theta_flag(value: float | None) -> float | None:
    """--theta-deg: finite, in [-MAX_ABS_THETA_DEG, MAX_ABS_THETA_DEG] (it is periodic)."""
    return finite("--theta-deg", value, -MAX_ABS_THETA_DEG, MAX_ABS_THETA_DEG, "deg")


def triplet_in(flag: str, text: str, low: float, high: float, unit: str,
               low_open: bool = False) -> np.ndarray:
    """:func:`parse_triplet` with each value inside ``[low, high]`` (``(low, high]``)."""
    values = parse_triplet(flag, text)
    too_low = (values <= low) if low_open else (values < low)
    if (too_low | (values > high)).any():
        raise ValueError(f"{flag} = {text!r} is not allowed: each must be in "
                         f"{'(' if low_open else '['}{low:g}, {high:g}] {unit}")
    return values


def _radius(args: argparse.Namespace) -> float:
    """--radius-mm alone (kinematics needs no other parameter)."""
    radius = length_flag("--radius-mm", args.radius_mm)
    return DEFAULT_PARAMETERS.radius_mm if radius is None else radius


#: RobotParameters field -> the flag that sets it (fields without a flag keep their default).
_FIELD_FLAGS = {"radius_mm": "--radius-mm", "fae_rest_length_mm": "--rest-length-mm",
                "fae_diameter_mm": "--diameter-mm"}


def _params(args: argparse.Namespace) -> RobotParameters:
    """Robot parameters from the common flags, each checked with its flag name."""
    d = DEFAULT_PARAMETERS
    radius = length_flag("--radius-mm", getattr(args, "radius_mm", None))
    rest = length_flag("--rest-length-mm", getattr(args, "rest_length_mm", None))
    diameter = length_flag("--diameter-mm", getattr(args, "diameter_mm", None))
    the_law = d.law
    law_csv, law_degree = getattr(args, "law_csv", None), getattr(args, "law_degree", None)
    if law_degree is not None and law_csv is None:
        raise ValueError(f"--law-degree = {law_degree} is not allowed without --law-csv: the "
                         "degree is that of the fit to --law-csv FILE")
    if law_csv is not None:
        degree = 2 if law_degree is None else law_degree
        the_law = _fit_from_csv(law_csv, degree, "--law-csv", "--law-degree").law
    fields = {
        "radius_mm": d.radius_mm if radius is None else radius,
        "fae_rest_length_mm": d.fae_rest_length_mm if rest is None else rest,
        "fae_diameter_mm": d.fae_diameter_mm if diameter is None else diameter,
    }
    has_diameter_flag = hasattr(args, "diameter_mm")
    limit = max_fae_diameter_mm(fields["radius_mm"])
    if fields["fae_diameter_mm"] >= limit:  # the one cross-field rule, in the flags' terms
        r = fields["radius_mm"]
        if has_diameter_flag:
            raise ValueError(
                f"--radius-mm = {r:g} with --diameter-mm = {fields['fae_diameter_mm']:g} is not "
                f"allowed: neighbouring FAEs would overlap; need --diameter-mm < sqrt(3) * "
                f"--radius-mm = {limit:.4g} mm (or --radius-mm > "
                f"{fields['fae_diameter_mm'] / math.sqrt(3.0):.4g} mm)"
            )
        raise ValueError(
            f"--radius-mm = {r:g} is not allowed: neighbouring FAEs of the default diameter "
            f"D = {fields['fae_diameter_mm']:g} mm would overlap; need --radius-mm > D / sqrt(3) "
            f"= {fields['fae_diameter_mm'] / math.sqrt(3.0):.4g} mm"
        )
    try:
        return RobotParameters(faus_per_fae=d.faus_per_fae, law=the_law, **fields)
    except ValueError as exc:  # name the flags and values, not only the fields
        given = ", ".join(f"{_FIELD_FLAGS[k]} = {v:g}" for k, v in fields.items()
                          if k != "fae_diameter_mm" or has_diameter_flag)
        raise ValueError(f"{given} is not allowed: {exc}") from exc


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


def _attitude_dict(theta: float, alpha: float, length: float, defined: bool) -> dict:
    return {"theta_deg": math.degrees(float(theta)), "alpha_deg": math.degrees(float(alpha)),
            "length_mm": float(length), "theta_defined": bool(defined)}


def _cmd_attitude(args: argparse.Namespace) -> dict:
    lengths = triplet_in("--lengths-mm", args.lengths_mm, MIN_LENGTH_MM, MAX_LENGTH_MM, "mm")
    radius = _radius(args)
    att = kinematics.attitude_from_lengths(lengths, radius)
    return _attitude_dict(*att) | {"radius_mm": radius}


def _cmd_lengths(args: argparse.Namespace) -> dict:
    theta = theta_flag(args.theta_deg)
    alpha = finite("--alpha-deg", args.alpha_deg, 0.0, 360.0, "deg", high_open=True)
    length = length_flag("--length-mm", args.length_mm)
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
        _check_reachable(args.position_mm, position, params)
        att, r = chain.inverse_chain_from_position(position, params)
        target = _attitude_dict(*att)
    else:
        missing = [f for f, v in (("--theta-deg", args.theta_deg), ("--alpha-deg", args.alpha_deg),
                                  ("--length-mm", args.length_mm)) if v is None]
        if missing:
            raise ValueError(f"{', '.join(missing)} missing: give --theta-deg, --alpha-deg and "
                             "--length-mm, or --position-mm X,Y,Z")
        theta = theta_flag(args.theta_deg)
        alpha = finite("--alpha-deg", args.alpha_deg, 0.0, 360.0, "deg", high_open=True)
        length = length_flag("--length-mm", args.length_mm)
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


def _check_reachable(text: str, position: np.ndarray, params: RobotParameters) -> None:
    """--position-mm inside the workspace's necessary bounds, before any solving."""
    max_distance, max_polar = workspace.reachable_bounds(params)
    distance = math.hypot(*position)  # hypot scales: no overflow at 1e308
    polar = math.atan2(math.hypot(position[0], position[1]), position[2])
    if distance > max_distance or polar > max_polar:
        raise ValueError(
            f"--position-mm = {text!r} is not allowed: outside the reachable workspace; need "
            f"distance from the base centre <= {max_distance:.6g} mm (the longest central "
            f"length the law gives) and angle from the z axis <= {math.degrees(max_polar):.4g} "
            f"deg (half the largest bend), so z > 0 (given: {distance:.4g} mm, "
            f"{math.degrees(polar):.4g} deg)"
        )


def _check_force_length(theta: float, alpha: float, length: float | None,
                        args: argparse.Namespace, params: RobotParameters) -> None:
    """--length-mm long enough that every FAE length of eqs. (1)-(3) is > 0."""
    if length is None:
        return
    bound = float(kinematics.shortest_fae_shortening_mm(
        np.asarray(theta), np.asarray(alpha), params.radius_mm))
    if length <= bound:
        raise ValueError(
            f"--length-mm = {length:g} with --alpha-deg = {args.alpha_deg:g}, --theta-deg = "
            f"{args.theta_deg:g} and --radius-mm = {params.radius_mm:g} is not allowed: the "
            f"shortest FAE would have length <= 0 (eqs. (1)-(3)); need --length-mm > "
            f"{bound:.6g} mm (R * alpha * max_i cos(theta + phi_i))"
        )


def _cmd_force(args: argparse.Namespace) -> dict:
    params = _params(args)
    theta = math.radians(theta_flag(args.theta_deg))
    length = length_flag("--length-mm", args.length_mm)
    if args.increments_kpa is not None:
        if args.force_n is not None or args.moment_nmm is not None:
            raise ValueError("--increments-kpa is not allowed together with --force-n or "
                             "--moment-nmm: give one direction")
        alpha = math.radians(finite("--alpha-deg", args.alpha_deg, 0.0, 180.0, "deg",
                                    high_open=True))
        dp_kpa = triplet_in("--increments-kpa", args.increments_kpa, -MAX_ABS_INCREMENT_KPA,
                            MAX_ABS_INCREMENT_KPA, "kPa")
        _check_force_length(theta, alpha, length, args, params)
        length = _force_length(theta, alpha, length, params)
        load = statics.load_for_increments(theta, alpha, length, dp_kpa * _KPA_TO_MPA, params)
    elif args.force_n is not None:
        alpha = math.radians(finite("--alpha-deg", args.alpha_deg, 0.0, 90.0, "deg",
                                    high_open=True))
        force = finite("--force-n", args.force_n, -MAX_ABS_FORCE_N, MAX_ABS_FORCE_N, "N")
        moment = finite("--moment-nmm", args.moment_nmm, -MAX_ABS_MOMENT_NMM,
                        MAX_ABS_MOMENT_NMM, "N*mm") or 0.0
        _check_force_length(theta, alpha, length, args, params)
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


#: Grids at least this large (samples) show a live progress line on stderr.
PROGRESS_MIN_SAMPLES = 100_000


def _cmd_workspace(args: argparse.Namespace) -> dict:
    params = _params(args)
    n = workspace.check_samples(args.samples, "--samples")
    if args.png is not None:
        png = Path(args.png)
        if png.suffix.lower() != ".png" or not png.parent.exists():
            raise ValueError(f"--png = {args.png!r} is not allowed: need a .png file name in an "
                             "existing folder")
    total = n**3
    if total >= PROGRESS_MIN_SAMPLES:
        with _Progress(total) as advance:
            out = workspace.scan_workspace(n, params, progress=advance)
    else:
        out = workspace.scan_workspace(n, params)
    if args.png is not None:
        drawn = workspace.plot_sample(n, params)
        out["png"] = str(workspace.plot_workspace(drawn, args.png, total_samples=total))
        out["plotted_samples"] = int(drawn.alpha_rad.size)
    return out


class _Progress:
    """Rich progress line on stderr (count, rate, elapsed); yields ``advance(done, total)``."""

    def __init__(self, total: int) -> None:
        from rich.console import Console
        from rich.progress import (
            BarColumn,
            MofNCompleteColumn,
            Progress,
            TextColumn,
            TimeElapsedColumn,
        )

        self._progress = Progress(
            TextColumn("workspace"), BarColumn(), MofNCompleteColumn(),
            TextColumn("samples, {task.fields[rate]}"), TimeElapsedColumn(),
            console=Console(stderr=True),
        )
        self._task = self._progress.add_task("workspace", total=total, rate="- samples/s")

    def __enter__(self):
        self._progress.start()

        def advance(done: int, total: int) -> None:
            elapsed = self._progress.tasks[0].elapsed or 0.0
            rate = f"{done / elapsed:,.0f} samples/s" if elapsed > 0 else "- samples/s"
            self._progress.update(self._task, completed=done, rate=rate)

        return advance

    def __exit__(self, *exc: object) -> None:
        self._progress.stop()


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
