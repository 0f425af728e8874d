"""The study engine's benchmark: the same study on 1 and 2 Dask workers and called directly.

* speed-up = wall(1 worker) / wall(2 workers), on the same fresh study (no cached points);
* per-point overhead = (wall(1 worker) - sum of the points' direct wall times) / points, where
  wall(N workers) runs from the first submission to the last result (the cluster's start and
  its workers' one-off imports are ``startup_s``, reported apart), and
  "direct" calls :func:`validation.sweep.pipeline.evaluate` point after point in one process
  with the workers' thread caps (one BLAS/MKL thread), so the difference is what Dask, the
  results table and the worker start-up add.

Run: ``pasoro sweep validation/studies/fau_quick.toml --out DIR --bench [--json]``.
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

from validation.sweep import pipeline
from validation.sweep.engine import WORKER_ENV
from validation.sweep.study import StudyPlan, execute


def direct_walls(plan: StudyPlan, workdir: Path) -> list[float]:
    """Each point's wall time (s) through the pipeline, called in this process."""
    walls = []
    for p in plan.points:
        start = time.perf_counter()
        pipeline.evaluate(plan.cases[p.key], plan.base_dir,
                          list(plan.spec.metrics.elongation_at_kpa), str(workdir / p.key))
        walls.append(time.perf_counter() - start)
    return walls


def _direct_in_subprocess(study_path: Path, out: Path) -> list[float]:
    env = {**os.environ, **WORKER_ENV}
    code = ("import json, sys; from pathlib import Path; "
            "from validation.sweep.benchmark import _direct_main; "
            "print(json.dumps(_direct_main(Path(sys.argv[1]), Path(sys.argv[2]))))")
    proc = subprocess.run([sys.executable, "-c", code, str(study_path), str(out)],
                          capture_output=True, text=True, env=env, check=False)
    if proc.returncode != 0:
        raise RuntimeError(f"direct baseline failed: {proc.stderr.strip()[-500:]}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


def _direct_main(study_path: Path, out: Path) -> list[float]:
    from validation.sweep.study import load_plan

    return direct_walls(load_plan(study_path, pipeline.check_case), out)


def run_benchmark(study_path: Path, plan: StudyPlan, out_dir: Path,
                  progress: Callable[..., None] | None = None) -> dict[str, Any]:
    """Direct, 1-worker and 2-worker runs of ``plan`` into fresh folders under ``out_dir``."""
    report = progress or (lambda *a, **k: None)
    report("bench", 0, 3, "direct")
    walls = _direct_in_subprocess(study_path, out_dir / "direct")
    report("bench", 1, 3, "1 worker")
    one = execute(plan, out_dir / "one_worker", workers=1, plots=False, progress=progress)
    report("bench", 2, 3, "2 workers")
    two = execute(plan, out_dir / "two_workers", workers=2, plots=False, progress=progress)
    report("bench", 3, 3, "done")
    n = len(plan.points)
    return {
        "points": n,
        "direct_total_s": sum(walls),
        "direct_point_s": walls,
        "startup_s": [one["startup_s"], two["startup_s"]],
        "one_worker_s": one["wall_s"],
        "two_workers_s": two["wall_s"],
        "speedup_2_vs_1": one["wall_s"] / two["wall_s"],
        "overhead_per_point_s": (one["wall_s"] - sum(walls)) / n,
        "failed": one["failed"] + two["failed"],
        "cpu_count": os.cpu_count(),
        "load_average_1min_at_end": os.getloadavg()[0],
    }
