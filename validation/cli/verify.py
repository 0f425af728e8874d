"""``pasoro verify [--quick | --full] [--json] [--only PATTERN] [--results DIR]``.

Runs the verification catalogue (:mod:`validation.verify`), prints a table (or, with
``--json``, one object: ``checks``, ``passed``, ``failed``, ``skipped``, ``wall_s``) and exits
1 if any check failed or could not run. Skipped checks (inputs absent) do not fail the run.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from validation.edge.progress import ProgressRenderer

_STATUS = {"passed": "ok", "failed": "FAIL", "skipped": "skip", "error": "ERROR"}


def _value(row: dict) -> str:
    return "-" if row["value"] is None else f"{row['value']:.3g}"


def _unit(row: dict) -> str:
    return row["unit"] or "rel."


def table(summary: dict) -> str:
    """The checks as a fixed-width table, one line each, then the failures' reasons."""
    rows = summary["checks"]
    width = max(len(r["name"]) for r in rows)
    lines = [f"{'check':{width}}  {'status':6}  {'value':>10}  {'tolerance':>12}  {'unit':5}  "
             "reference"]
    for r in rows:
        tol = f"{r['compare']} {r['tolerance']:.3g}"
        lines.append(f"{r['name']:{width}}  {_STATUS[r['status']]:6}  {_value(r):>10}  "
                     f"{tol:>12}  {_unit(r):5}  {r['reference']}")
    for r in rows:
        if r["status"] in ("error", "skipped") and r.get("message"):
            lines.append(f"{_STATUS[r['status']]}: {r['name']}: {r['message']}")
    return "\n".join(lines)


def _patterns(values: list[str] | None) -> list[str] | None:
    """--only: globs, repeated or comma-separated; an empty one is refused."""
    if values is None:
        return None
    patterns = [p.strip() for v in values for p in v.split(",")]
    if not all(patterns):
        raise ValueError(f"--only = {','.join(values)!r} is not allowed: empty pattern; give "
                         "a glob on the check names, e.g. 'fea.*'")
    return patterns


def _results_dir(value: str | None) -> Path | None:
    if value is None:
        return None
    path = Path(value)
    if not path.is_dir():
        raise ValueError(f"--results = {value!r} is not allowed: no such directory (the "
                         "cached robot FEA results)")
    return path


def _cmd_verify(args: argparse.Namespace) -> dict:
    level = "full" if args.full else "quick"
    only = _patterns(args.only)
    results = _results_dir(args.results)
    from validation.verify import catalogue  # the solvers load only when checks run

    chosen = catalogue.select(catalogue.all_checks(results), level, only)
    if not chosen:
        raise ValueError(f"--only = {','.join(args.only)!r} is not allowed: matches no check "
                         f"of --{level} (see pasoro verify --list)")
    if args.list:
        return {"checks": [{"name": c.name, "verifies": c.verifies, "reference": c.reference,
                            "level": c.level} for c in chosen]}
    with ProgressRenderer() as progress:
        summary = catalogue.run_checks(chosen, progress)
    summary["level"] = level
    if summary["failed"]:
        summary["_exit_code"] = 1
    if args.json:
        return summary
    print(table(summary), flush=True)
    return {k: summary[k] for k in ("level", "total", "passed", "failed", "skipped", "wall_s")
            } | ({"_exit_code": 1} if summary["failed"] else {})


def register(top: argparse._SubParsersAction, common: argparse.ArgumentParser) -> None:
    """Add ``pasoro verify`` to the top-level commands."""
    help_text = ("run the verification catalogue (FEA vs closed forms, tangents vs finite "
                 "differences, material fits, model identities, rig loop, FEA vs model); "
                 "exit 1 if a check fails")
    p = top.add_parser("verify", parents=[common], help=help_text, description=help_text)
    mode = p.add_mutually_exclusive_group()
    mode.add_argument("--quick", action="store_true",
                      help="the CI catalogue (default; about 10 s, at most 2 min on 2 cores)")
    mode.add_argument("--full", action="store_true", help="also the slower, finer variants")
    p.add_argument("--only", action="append", metavar="PATTERN",
                   help="run only checks whose name matches this glob (repeatable, or "
                   "comma-separated), e.g. 'fea.*' or '*tangent*'")
    p.add_argument("--results", metavar="DIR",
                   help="directory of robot FEA results for the fea-vs-model checks: result "
                   "*.json files or pasoro fea run output folders (summary.json); without it "
                   "they are skipped")
    p.add_argument("--list", action="store_true", help="list the selected checks, run none")
    p.set_defaults(handler=_cmd_verify)
