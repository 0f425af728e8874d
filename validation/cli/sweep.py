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

from validation.edge import files
from validation.edge.progress import ProgressRenderer

_SCHEDULER = re.compile(r"^(tcp|tls|inproc|ucx)://[\w.\-\[\]:]+$")


def _sweep(args: argparse.Namespace) -> dict[str, Any]:
    if args.workers is not None and not 1 <= args.workers <= 256:
        raise ValueError(f"--workers = {args.workers} is not allowed: integer in [1, 256]")
    if args.scheduler is not None and not _SCHEDULER.match(args.scheduler):
        raise ValueError(f"--scheduler = {args.scheduler!r} is not allowed: give an address "
                         "like tcp://127.0.0.1:8786")
    if args.bench and (args.workers is not None or args.scheduler is not None):
        raise ValueError("--bench is not allowed with --workers or --scheduler: it runs the "
                         "study on 1 and on 2 local workers itself")
    from validation.sweep import pipeline, study  # fea and dask load only when a study runs

    plan = study.load_plan(args.study, pipeline.check_case)
    out = files.output_dir("--out", args.out)
    if args.bench:
        from validation.sweep.benchmark import run_benchmark

        for sub in ("one_worker", "two_workers", "direct"):
            if (out / sub).exists() and any((out / sub).iterdir()):
                raise ValueError(f"--out = {str(out)!r} is not allowed for --bench: "
                                 f"{sub}/ exists (the benchmark needs fresh folders)")
        with ProgressRenderer(enabled=not args.no_progress) as progress:
            return run_benchmark(Path(args.study), plan, Path(out), progress=progress)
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
    p.add_argument("--bench", action="store_true",
                   help="benchmark: the study direct, on 1 and on 2 workers (speed-up, "
                        "per-point overhead)")
    p.add_argument("--no-progress", action="store_true", help="no progress on stderr")
    p.set_defaults(handler=_sweep)
