"""Benchmark of the shipped robot-scale cases (issue 10, item 6), run as
``pasoro fea bench --cases [NAME ...] [--out DIR] [--json]``.

Each case of ``validation/cases/`` runs as its own ``pasoro fea run CASE --out DIR/NAME
--json`` child process, one after the other, so that its peak resident memory is its own
(``os.wait4``'s ``ru_maxrss`` of the child: mesh, assembly and factorization). Reported per
case: DOFs, Newton iterations, wall time (s, meshing included; a cached mesh is reused),
solve time, seconds per Newton iteration (solve time / iterations), the linear solver's share
of the solve time, peak memory (GB), the last step's ``elongation_mm`` or the moving
platform's alpha/theta, and whether the budget is met. The summary JSON of a stopped child
keeps its converged steps, so a failed case still reports how far it came.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from validation.shipped_cases import case_file

#: name -> (wall-time budget (s), peak-memory budget (GB) or None), from issue 10.
BUDGETS: dict[str, tuple[float, float | None]] = {
    "fae_axisym": (20.0, None),
    "fae_3d": (180.0, 6.0),
    "robot_one_group": (600.0, 12.0),
}


def run_one(name: str, case: Path, out_dir: Path,
            progress: Callable[..., None] | None = None) -> dict[str, Any]:
    """Run the case file ``case`` (named ``name``) in a child process; its figures (see
    module doc). The child's stderr goes to ``out_dir/NAME/stderr.txt``, not to a pipe that
    a long run could fill."""
    out = out_dir / name
    out.mkdir(parents=True, exist_ok=True)
    cmd = [sys.executable, "-m", "validation.cli", "fea", "run", str(case), "--out", str(out),
           "--json", "--no-progress"]
    if progress is not None:
        progress("bench", 0, 1, f"{name}: running")
    start = time.perf_counter()
    with open(out / "stderr.txt", "wb") as err:
        child = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=err)
        _, status, usage = os.wait4(child.pid, 0)
    wall = time.perf_counter() - start
    stderr = (out / "stderr.txt").read_text(errors="replace")
    code = os.waitstatus_to_exitcode(status)
    summary_path = out / "summary.json"
    summary = json.loads(summary_path.read_text()) if summary_path.is_file() else {}
    iterations = summary.get("newton_iterations_total") or sum(
        s.get("newton_iterations", 0) for s in summary.get("steps", []))
    solve_s = summary.get("solve_s")
    timings = summary.get("timings", {})
    last = summary.get("steps", [{}])[-1] if summary.get("steps") else {}
    row: dict[str, Any] = {
        "case": name,
        "exit_code": code,
        "status": summary.get("status", "no summary"),
        "message": summary.get("message", stderr.strip().splitlines()[-1:] or ""),
        "dofs": summary.get("dofs"),
        "elements": summary.get("elements"),
        "steps": len(summary.get("steps", [])),
        "newton_iterations": iterations,
        "wall_s": wall,
        "mesh_s": summary.get("mesh_s"),
        "solve_s": solve_s,
        "s_per_iteration": solve_s / iterations if solve_s and iterations else None,
        "linear_solve_share": (timings.get("linear_solve_s", 0.0) / solve_s
                               if solve_s else None),
        "assembly_share": timings.get("assembly_s", 0.0) / solve_s if solve_s else None,
        "peak_memory_gb": usage.ru_maxrss / 1024**2,  # ru_maxrss is in KiB on Linux
        "pressure_kpa": last.get("pressure_kpa"),
        "elongation_mm": last.get("elongation_mm"),
        "elongation_source": last.get("elongation_source"),
    }
    body = (last.get("rigid_bodies") or {}).get("platform_moving")
    if body:
        row["alpha_deg"], row["theta_deg"] = body["alpha_deg"], body["theta_deg"]
    budget_s, budget_gb = BUDGETS.get(name, (None, None))
    row["budget_s"], row["budget_gb"] = budget_s, budget_gb
    row["met"] = bool(
        code == 0 and (budget_s is None or wall <= budget_s)
        and (budget_gb is None or row["peak_memory_gb"] <= budget_gb))
    if progress is not None:
        progress("bench", 1, 1, f"{name}: {row['status']} in {wall:.0f} s")
    return row


def run_cases(names: list[str], out_dir: str | Path,
              progress: Callable[..., None] | None = None) -> dict[str, Any]:
    """Run the named shipped cases one after the other; ``{"cases": [row, ...]}``."""
    cases = [case_file(name, "--cases") for name in names]  # all before the first (long) run
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    rows = [run_one(name, case, out, progress) for name, case in zip(names, cases, strict=True)]
    result = {"cases": rows, "cpu_count": os.cpu_count(), "command":
              "pasoro fea bench --cases " + " ".join(names)}
    (out / "bench.json").write_text(json.dumps(result, indent=2) + "\n")
    return result


def format_table(result: dict[str, Any]) -> str:
    """The rows as a Markdown table (the form docs/benchmarks.md keeps)."""
    head = ("| case | DOFs | steps | iterations | wall (s) | s/iteration | linear solve share | "
            "peak memory (GB) | result | budget | met |")
    lines = [head, "|" + "---|" * 11]

    def fmt(v: Any, spec: str) -> str:
        return "" if v is None else format(v, spec)

    for r in result["cases"]:
        if r.get("alpha_deg") is not None:
            res = f"alpha {r['alpha_deg']:.2f} deg, theta {r['theta_deg']:.1f} deg"
        elif r.get("elongation_mm") is not None:
            res = f"elongation {r['elongation_mm']:.2f} mm"
        else:
            res = r["status"]
        budget = "" if r["budget_s"] is None else f"{r['budget_s']:.0f} s" + (
            "" if r["budget_gb"] is None else f", {r['budget_gb']:.0f} GB")
        lines.append(
            f"| {r['case']} | {fmt(r['dofs'], ',')} | {r['steps']} | "
            f"{fmt(r['newton_iterations'], 'd')} | {r['wall_s']:.1f} | "
            f"{fmt(r['s_per_iteration'], '.2f')} | {fmt(r['linear_solve_share'], '.2f')} | "
            f"{r['peak_memory_gb']:.2f} | {res} ({r['status']}) | {budget} | "
            f"{'yes' if r['met'] else 'no'} |")
    return "\n".join(lines)
