"""A whole study: plan (validate every point's case before any work), execute, export, plot."""

from __future__ import annotations

import importlib.metadata
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from validation.sweep import overrides
from validation.sweep.engine import dask_client, run_points
from validation.sweep.spec import Point, StudySpec, design_points
from validation.sweep.store import StudyStore, write_parquet


def pasoro_version() -> str:
    try:
        return importlib.metadata.version("pasoro")
    except importlib.metadata.PackageNotFoundError:
        return "0+unknown"


@dataclass
class StudyPlan:
    spec: StudySpec
    base_case: dict[str, Any]
    base_dir: str
    points: list[Point]
    cases: dict[str, dict[str, Any]]  # point key -> the point's case dict


def plan(spec: StudySpec, base_case: dict[str, Any], base_dir: str,
         check_case: Callable[[dict[str, Any], str], None]) -> StudyPlan:
    """The study's points with their cases, each checked by ``check_case`` (raises
    ``ValueError`` naming the point and the key) before anything is meshed or solved."""
    points = design_points(spec, base_case, pasoro_version())
    cases: dict[str, dict[str, Any]] = {}
    for p in points:
        try:
            case = overrides.apply(base_case, p.params)
            check_case(case, base_dir)
        except ValueError as exc:
            raise ValueError(f"study point {p.index} {p.params}: {exc}") from None
        cases[p.key] = case
    return StudyPlan(spec, base_case, base_dir, points, cases)


def load_plan(study_path: str | Path,
              check_case: Callable[[dict[str, Any], str], None]) -> StudyPlan:
    """Read the study file and its base case; every point's case checked before any work."""
    from validation.edge import errors, files

    spec_path = files.input_file("STUDY", study_path)
    spec = errors.validate(StudySpec, files.read_toml("STUDY", spec_path))
    case_path = (spec_path.parent / spec.study.case).resolve()
    base_case = files.read_toml("study.case", files.input_file("study.case", case_path))
    return plan(spec, base_case, str(case_path.parent), check_case)


def execute(study: StudyPlan, out_dir: Path, *, workers: int | None = None,
            scheduler: str | None = None, plots: bool = True,
            progress: Callable[..., None] | None = None) -> dict[str, Any]:
    """Run the plan into ``out_dir`` (``results.sqlite``, ``results.parquet``, plots)."""
    out_dir.mkdir(parents=True, exist_ok=True)
    table = out_dir / "results.sqlite"
    started = time.perf_counter()
    with StudyStore(table) as store:
        with dask_client(workers, scheduler) as client:
            startup = time.perf_counter() - started
            outcome = run_points(client, study.points, study.cases, study.base_dir,
                                 list(study.spec.metrics.elongation_at_kpa), store,
                                 out_dir / "points", progress=progress)
        keys = {p.key for p in study.points}
        rows = [r for r in store.rows() if r["key"] in keys]
    parquet = write_parquet(rows, out_dir / "results.parquet") if rows else None
    figures = [str(f) for f in (plot_rows(rows, out_dir / "plots") if plots else [])]
    failures = [{"index": r["index"], "params": r["params"], "error": r["error"]}
                for r in rows if r["status"] == "failed"]
    return {
        "points": outcome.points,
        "done": outcome.done,
        "failed": outcome.failed,
        "skipped": outcome.skipped,
        "results": str(table),
        "parquet": None if parquet is None else str(parquet),
        "plots": figures,
        "failures": failures,
        "startup_s": startup,
        "wall_s": outcome.wall_s,
    }


def plot_rows(rows: list[dict[str, Any]], out_dir: Path) -> list[Path]:
    from validation.sweep.plots import plot_study

    return plot_study(rows, out_dir)
