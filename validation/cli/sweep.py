"""``pasoro sweep STUDY.toml --out DIR [--workers N | --scheduler tcp://HOST:PORT] [--json]``.

Runs a design study (see :mod:`validation.sweep.spec` for the study file) on
``dask.distributed``: a ``LocalCluster`` of ``--workers`` processes by default, or a running
scheduler. Results: ``DIR/results.sqlite`` (one row per point, keyed by the hash of its
inputs; a re-run skips done points), ``DIR/results.parquet`` and ``DIR/plots/``. Exit code 1
if any point failed (each failure is in the table and in ``failures`` with its reason).
"""

from __future__ import annotations

import argparse
import re
from pathlib import Path
from typing import Any

from validation.edge import errors, files
from validation.edge.progress import ProgressRenderer
from validation.sweep import study
from validation.sweep.spec import StudySpec

_SCHEDULER = re.compile(r"^(tcp|tls|inproc|ucx)://[\w.\-\[\]:]+$")


def check_case(case: dict[str, Any], base_dir: str) -> None:
    """A point's case must be a valid case file (fails naming the key)."""
    from validation.cli.fea import case_from_dict

    case_from_dict(case, base_dir=base_dir)


def _sweep(args: argparse.Namespace) -> dict[str, Any]:
    if args.workers is not None and not 1 <= args.workers <= 256:
        raise ValueError(f"--workers = {args.workers} is not allowed: integer in [1, 256]")
    if args.scheduler is not None and not _SCHEDULER.match(args.scheduler):
        raise ValueError(f"--scheduler = {args.scheduler!r} is not allowed: give an address "
                         "like tcp://127.0.0.1:8786")
    spec_path = files.input_file("STUDY", args.study)
    spec = errors.validate(StudySpec, files.read_toml("STUDY", spec_path))
    case_path = (spec_path.parent / spec.study.case).resolve()
    base_case = files.read_toml("study.case", files.input_file("study.case", case_path))
    out = files.output_dir("--out", args.out)
    plan = study.plan(spec, base_case, str(case_path.parent), check_case)
    with ProgressRenderer(enabled=not args.no_progress) as progress:
        result = study.execute(plan, Path(out), workers=args.workers,
                               scheduler=args.scheduler, plots=not args.no_plots,
                               progress=progress)
    if result["failed"]:
        result["_exit_code"] = 1
    return result


def register(top: argparse._SubParsersAction, common: argparse.ArgumentParser) -> None:
    """Add ``pasoro sweep`` to the top-level commands."""
    p = top.add_parser(
        "sweep",
        parents=[common],
        help="design study: parameters -> FEA points on Dask -> one results table + plots",
        description=__doc__.split("\n\n", 1)[1] if __doc__ else None,
    )
    p.add_argument("study", metavar="STUDY.toml", help="study file (validation/studies/*.toml)")
    p.add_argument("--out", required=True, metavar="DIR", help="results folder (created)")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--workers", type=int, metavar="N",
                       help="local worker processes (default: 2, or 1 on a 1-core machine)")
    where.add_argument("--scheduler", metavar="ADDRESS",
                       help="a running dask scheduler, e.g. tcp://127.0.0.1:8786")
    p.add_argument("--no-plots", action="store_true", help="skip the PNG plots")
    p.add_argument("--no-progress", action="store_true", help="no progress on stderr")
    p.set_defaults(handler=_sweep)
