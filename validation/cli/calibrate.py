"""``pasoro fea calibrate CASE --target paper|CSV --params KEY[,KEY...] --out DIR [--json]``.

Fits the free parameters of a case (a ``[part]`` FAU/FAE case, or any case with a ``top``
boundary) so its FEA dL(P) matches the target: the paper's FAE law with zero offset (a third
of it for one FAU), or a CSV of ``pressure_kpa,elongation_mm`` rows. Writes to DIR:
``evaluations.jsonl`` (every evaluation as it is made), ``calibration.json``,
``geometry.toml`` + ``case.toml`` (the calibrated configuration) and ``calibration.png``.
Core: :mod:`validation.calibrate`; the choice of parameters: docs/calibration.md.
"""

from __future__ import annotations

import argparse
import csv
import io
import math
from collections.abc import Callable
from dataclasses import asdict
from typing import Any

from validation.edge import files
from validation.edge.progress import ProgressRenderer


def parse_target_csv(text: str) -> list[tuple[float, float]]:
    """Rows of ``pressure_kpa,elongation_mm`` (an optional header with those names)."""
    rows: list[tuple[float, float]] = []
    for n, row in enumerate(csv.reader(io.StringIO(text)), start=1):
        if not row or all(not c.strip() for c in row) or row[0].lstrip().startswith("#"):
            continue
        cells = [c.strip() for c in row]
        if n == 1 and cells[:2] == ["pressure_kpa", "elongation_mm"] and len(cells) == 2:
            continue
        if len(cells) != 2:
            raise ValueError(f"row {n} has {len(cells)} columns: need pressure_kpa,elongation_mm")
        try:
            p, e = float(cells[0]), float(cells[1])
        except ValueError:
            raise ValueError(f"row {n} = {','.join(cells)!r} is not allowed: two numbers "
                             "pressure_kpa,elongation_mm") from None
        if not (math.isfinite(p) and math.isfinite(e)) or p < 0:
            raise ValueError(f"row {n}: pressure_kpa = {p:g} must be finite and >= 0, "
                             f"elongation_mm = {e:g} finite")
        rows.append((p, e))
    return rows


def _target(value: str, case: dict[str, Any]):
    from validation.calibrate.target import paper_target, target_from_rows

    if value == "paper":
        kind = case.get("part", {}).get("kind") if isinstance(case.get("part"), dict) else None
        # one FAU carries a third of the FAE's elongation (three FAUs, one pressure)
        return paper_target(1.0 / 3.0 if kind == "fau" else 1.0)
    path = files.input_file("--target", value)
    try:
        return target_from_rows(parse_target_csv(files.read_text("--target", path)),
                                name=path.name)
    except ValueError as exc:
        raise ValueError(f"--target {value}: {exc}") from None


def _start(text: str, keys: list[str]) -> dict[str, float]:
    """``--start KEY=VALUE,...``: a starting point for every fitted key."""
    out: dict[str, float] = {}
    for item in text.split(","):
        key, sep, value = item.partition("=")
        try:
            out[key.strip()] = float(value) if sep else float("nan")
        except ValueError:
            out[key.strip()] = float("nan")
        if not math.isfinite(out[key.strip()]):
            raise ValueError(f"--start item {item!r} is not allowed: KEY=NUMBER")
    if sorted(out) != sorted(keys):
        raise ValueError(f"--start keys {sorted(out)} are not allowed: give each --params key "
                         f"once ({', '.join(keys)})")
    return out


def _calibrate(args: argparse.Namespace) -> dict[str, Any]:
    from validation.calibrate.evaluate import Evaluator
    from validation.calibrate.fit import METHODS, calibrate
    from validation.calibrate.output import calibrated_case, dumps_toml, plot_curves
    from validation.calibrate.parameters import free_parameters

    case_path = files.input_file("CASE", args.case)
    case = files.read_toml("CASE", case_path)
    keys = [k.strip() for k in args.params.split(",") if k.strip()]
    try:
        free = free_parameters(keys)
    except ValueError as exc:
        raise ValueError(f"--params: {exc}") from None
    if args.method not in METHODS:
        raise ValueError(f"--method = {args.method!r} is not allowed: one of {', '.join(METHODS)}")
    if not 0 <= args.seed_points <= 64:
        raise ValueError(f"--seed-points = {args.seed_points} is not allowed: integer in [0, 64]")
    if not 1 <= args.max_evals <= 1000:
        raise ValueError(f"--max-evals = {args.max_evals} is not allowed: integer in [1, 1000]")
    start = _start(args.start, [p.key for p in free]) if args.start else None
    target = _target(args.target, case)
    base_dir = str(case_path.parent)
    from validation.parts import resolve_part

    parse_case = args.parse_case

    # the whole case (and its [part] mesh, then cached) is checked before any solve
    resolved, _ = resolve_part(case, base_dir, args.cache_dir)
    parse_case(resolved, base_dir)
    out = files.output_dir("--out", args.out)
    log = out / "evaluations.jsonl"
    log.write_text("", encoding="utf-8")
    with ProgressRenderer(enabled=not args.no_progress) as progress:
        evaluator = Evaluator(case, base_dir, target, log_path=log,
                              cache_dir=args.cache_dir, budget=args.max_evals, progress=progress,
                              parse=parse_case)
        result = calibrate(evaluator, free, seed_points=args.seed_points, method=args.method,
                           seed=args.seed, start=start)
    best = result.best
    summary: dict[str, Any] = {
        "case": str(case_path), "target": target.name, "params": keys, "method": args.method,
        "message": result.message, "evaluations": len(result.evaluations),
        "wall_s": sum(e.wall_s for e in result.evaluations),
        "target_range_mm": target.range_mm,
        "default_rms_mm": result.default.rms_mm,
        "default_rms_percent": result.default.rms_percent,
        "log": str(log),
    }
    if best is None:
        summary["_exit_code"] = 1
        summary["error"] = "no evaluation reached the target's highest pressure"
    else:
        cal_case, geometry = calibrated_case(case, best.params, base_dir)
        if geometry is not None:
            (out / "geometry.toml").write_text(
                "# calibrated by pasoro fea calibrate (see calibration.json)\n"
                + dumps_toml(geometry), encoding="utf-8")
            summary["geometry"] = str(out / "geometry.toml")
        (out / "case.toml").write_text(
            f"# calibrated by pasoro fea calibrate from {case_path.name} to {target.name}\n"
            + dumps_toml(cal_case), encoding="utf-8")
        summary.update({
            "fitted": best.params, "rms_mm": best.rms_mm, "rms_percent": best.rms_percent,
            "elongation_source": best.info.get("elongation_source"),
            "case_out": str(out / "case.toml"),
            "table": [{"pressure_kpa": float(p), "fea_mm": float(t + r), "target_mm": float(t),
                       "difference_mm": float(r)}
                      for p, t, r in zip(target.pressures_kpa, target.elongation_mm,
                                         best.residuals_mm, strict=True)],
        })
    short = ", ".join(k.rsplit(".", 1)[-1] for k in keys)
    summary["png"] = str(plot_curves(target, result.default, best, out / "calibration.png",
                                     f"{case_path.name}: {short}"))
    import json

    (out / "calibration.json").write_text(
        json.dumps({**summary, "best": None if best is None else asdict(best)}, indent=2,
                   allow_nan=True) + "\n", encoding="utf-8")
    return summary


def register(group: argparse._SubParsersAction, common: argparse.ArgumentParser,
             parse_case: Callable[[dict, str], Any]) -> None:
    """Add ``pasoro fea calibrate`` to the ``fea`` group; ``parse_case(dict, base_dir)`` is
    the group's case parser (passed in, so this module needs no import of the fea edge)."""
    p = group.add_parser(
        "calibrate", parents=[common],
        help="fit geometry/material parameters so the FEA dL(P) matches a target curve",
        description=__doc__.split("\n\n", 1)[1] if __doc__ else None,
    )
    p.add_argument("case", metavar="CASE.toml",
                   help="case file (e.g. validation/cases/fau_axisym.toml)")
    p.add_argument("--target", required=True, metavar="paper|CSV",
                   help="'paper' (the paper's law, zero offset; /3 for an FAU) or a CSV of "
                        "pressure_kpa,elongation_mm rows")
    p.add_argument("--params", required=True, metavar="KEY[,KEY...]",
                   help="fitted keys: material.stiffness_scale, material.hardening_scale, "
                        "part.fau.fold_depth_mm, "
                        "part.fau.expansion_wall_thickness_mm, part.fau.expansion_zone_height_mm")
    p.add_argument("--out", required=True, metavar="DIR", help="output folder (created)")
    p.add_argument("--method", default="least_squares",
                   help="least_squares (default) | nelder-mead | powell")
    p.add_argument("--seed-points", type=int, default=4, metavar="N",
                   help="Latin-hypercube seed points besides the default (default 4)")
    p.add_argument("--start", metavar="KEY=VALUE[,...]",
                   help="a starting point (every --params key), evaluated as a seed")
    p.add_argument("--seed", type=int, default=0, help="Latin hypercube seed (default 0)")
    p.add_argument("--max-evals", type=int, default=30, metavar="N",
                   help="most FEA evaluations (default 30); the best so far is kept")
    p.add_argument("--cache-dir", metavar="DIR", help="mesh cache (default ~/.cache/pasoro/meshes)")
    p.add_argument("--no-progress", action="store_true", help="no progress on stderr")
    p.set_defaults(handler=_calibrate, parse_case=parse_case)
