"""Run a study's points on ``dask.distributed`` and write each result as it arrives.

The same call runs on a ``LocalCluster`` (``workers`` processes, one thread each: the FEA's
linear solver is given one thread per worker, so N workers use N cores) or on any running
scheduler by address. Points already ``done`` in the table are skipped; each finished point is
committed before the next is awaited, so a stopped study keeps what it did.
"""

from __future__ import annotations

import contextlib
import logging
import os
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from validation.sweep.spec import Point
from validation.sweep.store import StudyStore

#: Environment of each local worker: one BLAS/MKL/OpenMP thread per process, and no
#: statistical profiler (it samples the task thread's stack every 10 ms).
WORKER_ENV = {"OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1",
              "MPLBACKEND": "Agg", "DASK_DISTRIBUTED__WORKER__PROFILE__ENABLED": "False"}
#: Dask's nanny starts workers with this variable set (to hand freed memory back to the
#: OS). Setting it turns off glibc's adaptive mmap threshold, so every large numpy temporary
#: of the FEA assembly is a fresh mmap with its page faults: the assembly ran 1.85x slower
#: on a worker (docs/sweep.md). Local workers start without it.
NANNY_ENV_DROPPED = ("MALLOC_TRIM_THRESHOLD_",)


@dataclass
class StudyOutcome:
    points: int
    done: int
    failed: int
    skipped: int
    wall_s: float


def warm_up() -> str:
    """Import the pipeline's heavy modules once per worker (start-up, not per-point cost)."""
    import fea.solve  # noqa: F401
    import geometry.verification  # noqa: F401
    import validation.sweep.pipeline  # noqa: F401

    return "ready"


@contextlib.contextmanager
def dask_client(workers: int | None = None, scheduler: str | None = None) -> Iterator[Any]:
    """A ``distributed.Client``: to ``scheduler`` if given, else a fresh ``LocalCluster``."""
    from distributed import Client, LocalCluster

    if scheduler is not None:
        client = Client(scheduler, timeout=30)
        client.run(warm_up)
        try:
            yield client
        finally:
            client.close()
        return
    import dask

    n = workers or max(1, min(2, os.cpu_count() or 1))
    # Nanny-spawned workers inherit os.environ at start; set the thread caps for them only.
    saved = {k: os.environ.get(k) for k in WORKER_ENV}
    os.environ.update(WORKER_ENV)
    nanny_env = {k: v for k, v in dask.config.get("distributed.nanny.pre-spawn-environ").items()
                 if k not in NANNY_ENV_DROPPED}
    try:
        with dask.config.set({"distributed.nanny.pre-spawn-environ": nanny_env}):
            cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                   dashboard_address=None, silence_logs=logging.ERROR)
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v
    client = Client(cluster)
    client.run(warm_up)
    try:
        yield client
    finally:
        client.close()
        cluster.close()


def run_points(
    client: Any,
    points: list[Point],
    cases: dict[str, dict[str, Any]],
    base_dir: str,
    elongation_at_kpa: list[float],
    store: StudyStore,
    workdir: Path,
    progress: Callable[..., None] | None = None,
    evaluate: Callable[..., dict[str, Any]] | None = None,
) -> StudyOutcome:
    """Submit every point not yet done, record each result as it completes."""
    from distributed import as_completed

    from validation.sweep import pipeline

    evaluate = evaluate or pipeline.evaluate
    start = time.perf_counter()
    finished = store.done_keys()
    todo = [p for p in points if p.key not in finished]
    skipped = len(points) - len(todo)
    done = failed = 0
    report = progress or (lambda *a, **k: None)
    total = len(todo)

    slots = max(1, len(client.scheduler_info().get("workers", {})))

    def status(left_in_flight: int) -> None:
        running = min(slots, left_in_flight)
        elapsed = time.perf_counter() - start
        rate = (done + failed) / elapsed * 60.0 if elapsed > 0 else 0.0
        left = total - done - failed
        eta = f"{left / rate:.1f} min" if rate > 0 and left else "-"
        report("sweep", done + failed, total,
               f"done {done}, failed {failed}, running {running}, skipped {skipped}, "
               f"{rate:.2f} points/min, ETA {eta}")

    futures = {}
    for p in todo:
        fut = client.submit(evaluate, cases[p.key], base_dir, elongation_at_kpa,
                            str(workdir / p.key), key=f"pasoro-point-{p.key}", pure=False)
        futures[fut] = p
    status(min(total, len(futures)))
    for fut in as_completed(futures):
        p = futures[fut]
        try:
            result = fut.result()
        except Exception as exc:  # the worker died or the task could not run
            result = {"status": "failed", "metrics": {}, "error": f"{type(exc).__name__}: "
                      f"{exc}", "wall_s": None, "worker": None}
        store.record(p.key, p.index, p.params, result["status"], result["metrics"],
                     result["error"], result["wall_s"], result["worker"])
        if result["status"] == "done":
            done += 1
        else:
            failed += 1
        status(total - done - failed)
    return StudyOutcome(len(points), done, failed, skipped, time.perf_counter() - start)
