"""``pasoro report``: the model-vs-FEA-vs-experiment report, one self-contained HTML page.

``pasoro report --out DIR [--rig-db FILE [--run N ...]] [--fea-results D ...] [--quick]
[--json]`` writes ``DIR/index.html`` (images embedded, no external URLs), ``DIR/report.json``
(every number of the page), ``DIR/figures/*.png`` and ``DIR/cache/`` (FEA results keyed by
the case file's hash and the package version, so a second run redoes only what changed).
``--fea-results``: ``pasoro fea run`` results of the report's cases to use instead of the
cache or a run (:func:`validation.report.fea_source.given_results`), read before any work.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def _handle(args: argparse.Namespace) -> dict:
    from validation.edge import files
    from validation.edge.progress import ProgressRenderer

    if args.run and args.rig_db is None:
        raise ValueError(f"--run = {args.run} is not allowed: only together with --rig-db")
    for n in args.run or ():
        if n < 1:
            raise ValueError(f"--run = {n} is not allowed: run ids are integers >= 1")
    rig_db = files.input_file("--rig-db", args.rig_db) if args.rig_db is not None else None
    if rig_db is not None:
        from validation.report.rig_source import read_runs

        read_runs(rig_db, list(args.run) or None)  # unknown ids and bad files fail now
    given = None
    if args.fea_results:
        from validation.report.fea_source import given_results

        given = given_results(args.fea_results)  # missing or empty folders fail now
    out = files.output_dir("--out", args.out)

    from validation.report import ReportOptions, build_report

    opts = ReportOptions(out_dir=out, rig_db=rig_db, runs=tuple(args.run or ()),
                         quick=args.quick, solve_3d=args.solve_3d, given_fea=given,
                         argv=tuple(sys.argv[2:]) if len(sys.argv) > 2
                         else ("--out", str(args.out)))
    with ProgressRenderer(enabled=not args.no_progress) as progress:
        result = build_report(opts, progress)
    rep = result.report
    return {
        "html": str(result.html),
        "json": str(result.json),
        "figures": [str(p) for p in result.figures],
        "mode": rep["mode"],
        "wall_s": rep["wall_s"],
        "fea": {r["name"]: r["status"] + (f" ({r['reason']})" if r["reason"] else "")
                for r in rep["fea"]},
        "fea_law": rep["fea_law"],
        **({"fea_given": {r["name"]: r["provenance"] for r in rep["fea"]
                          if r["status"] == "given"}} if given else {}),
        "rig_runs": len(rep["rig"]["runs"]),
        "comparisons": sum(len(q["comparisons"]) for q in rep["quantities"]),
    }


def register(top: argparse._SubParsersAction, common: argparse.ArgumentParser) -> None:
    """Add ``pasoro report`` to the top-level commands."""
    p = top.add_parser(
        "report",
        parents=[common],
        help="model vs FEA vs experiment: one self-contained HTML page (+ report.json)",
        description=(
            "Run (or reuse from DIR/cache, or take from --fea-results) the FEA cases, fit the "
            "model's law to the FEA, "
            "read rig runs (or run a short protocol on the simulator, labelled 'simulated "
            "rig') and write DIR/index.html, DIR/report.json and DIR/figures/: FAE dL(P), "
            "platform alpha and theta (Fig. 19), blocked force at alpha 15 and 30 deg "
            "(Figs. 21-24), with RMSE, max |difference| and % of range per comparison. "
            "Units: kPa, mm, deg, N."),
    )
    p.add_argument("--out", required=True, metavar="DIR", help="output folder (created)")
    p.add_argument("--rig-db", metavar="FILE", type=Path,
                   help="SQLite run database of pasoro rig run (read only)")
    p.add_argument("--run", metavar="N", type=int, nargs="+",
                   help="run ids of --rig-db to use (default: all)")
    p.add_argument("--quick", action="store_true",
                   help="solve only the axisymmetric FAE; robot FEA from the cache or the "
                        "model (stated in the page)")
    p.add_argument("--solve-3d", action="store_true",
                   help="also solve the 3D cases (fae_3d, robot_*) without a cached result: "
                        "hours and >12 GB on 2 cores today (docs/robot-fea.md)")
    p.add_argument("--fea-results", metavar="DIR", nargs="+", action="extend",
                   help="pasoro fea run results to use instead of the cache or a run: each "
                        "DIR (repeatable, or several after one flag) is searched recursively "
                        "for run summaries (pasoro fea run CASE.toml --out D writes "
                        "D/summary.json), each matched to a report case by the stem of its "
                        "recorded case path (e.g. robot_one_group), or named as CASE=DIR (a run "
                        "of an edited copy: its case is checked against the shipped CASE); a "
                        "stopped or failed run's converged steps are used; shown as status "
                        "'given' with the folder")
    p.add_argument("--no-progress", action="store_true", help="no progress on stderr")
    p.set_defaults(handler=_handle)
