"""``pasoro sweep``: designs, overrides, the results table, and real Dask execution.

References: closed forms (the quarter ring's area; the thick cylinder's inner stretch), the
Latin hypercube's defining property, the library's coefficients, SQLite's integrity check.
"""

from __future__ import annotations

import json
import math
import os
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from fea.closed_form import YeohCoefficients, inner_stretch
from fea.materials.library import get_material
from validation import cli
from validation.sweep import overrides
from validation.sweep.spec import StudySpec, design_values
from validation.sweep.store import StudyStore

ROOT = Path(__file__).resolve().parents[2]

CASE = """
[geometry]
kind = "thick_cylinder"
inner_radius_mm = 5.0
outer_radius_mm = 10.0
[mesh]
size_mm = 2.5
order = 2
[material]
model = "yeoh"
c10_mpa = 0.011
c20_mpa = 0.0002
incompressible = true
[load]
cavity_pressure_kpa = 5.0
steps = 4
[output]
vtu = false
png = false
"""


def _study(tmp_path: Path, parameters: str, design: str = "grid", extra: str = "") -> Path:
    (tmp_path / "case.toml").write_text(CASE)
    path = tmp_path / "study.toml"
    path.write_text(f'[study]\ncase = "case.toml"\ndesign = "{design}"\n{extra}\n{parameters}')
    return path


def _run(argv: list[str], capsys) -> tuple[int, dict, str]:
    code = cli.run(argv)
    captured = capsys.readouterr()
    out = captured.out
    return code, (json.loads(out) if out.strip().startswith("{") else {}), captured.err


def _spec(**study) -> StudySpec:
    return StudySpec.model_validate(study)


# ---------------------------------------------------------------- designs and overrides


def test_grid_is_the_cartesian_product_and_list_zips():
    grid = _spec(study={"case": "c.toml"}, parameter=[
        {"key": "a.x", "values": [1, 2]}, {"key": "a.y", "low": 0.0, "high": 1.0, "count": 3}])
    values = design_values(grid)
    assert len(values) == 6
    assert {(v["a.x"], v["a.y"]) for v in values} == {(x, y) for x in (1, 2)
                                                      for y in (0.0, 0.5, 1.0)}
    listed = _spec(study={"case": "c.toml", "design": "list"}, parameter=[
        {"key": "a.x", "values": [1, 2, 3]}, {"key": "a.y", "values": [4, 5, 6]}])
    assert [(v["a.x"], v["a.y"]) for v in design_values(listed)] == [(1, 4), (2, 5), (3, 6)]


def test_latin_hypercube_has_one_sample_per_stratum_and_is_seeded():
    spec = _spec(study={"case": "c.toml", "design": "lhs", "samples": 10, "seed": 3},
                 parameter=[{"key": "a.x", "low": 2.0, "high": 4.0},
                            {"key": "a.y", "low": -1.0, "high": 1.0}])
    values = design_values(spec)
    for key, low, high in (("a.x", 2.0, 4.0), ("a.y", -1.0, 1.0)):
        strata = np.floor((np.array([v[key] for v in values]) - low) / (high - low) * 10)
        assert sorted(strata.astype(int)) == list(range(10))
    assert design_values(spec) == values
    other = _spec(study={"case": "c.toml", "design": "lhs", "samples": 10, "seed": 4},
                  parameter=[{"key": "a.x", "low": 2.0, "high": 4.0},
                             {"key": "a.y", "low": -1.0, "high": 1.0}])
    assert design_values(other) != values


def test_stiffness_scale_scales_the_library_coefficients():
    lib = get_material("dragon-skin-10-medium")
    case = {"material": {"name": "dragon-skin-10-medium", "incompressible": True}}
    out = overrides.apply(case, {"material.stiffness_scale": 1.5, "load.steps": 7})
    assert out["material"]["c10_mpa"] == pytest.approx(1.5 * lib.c10_mpa, rel=1e-12)
    assert out["material"]["c20_mpa"] == pytest.approx(1.5 * lib.c20_mpa, rel=1e-12)
    assert out["material"]["incompressible"] is True
    assert out["load"]["steps"] == 7
    assert case == {"material": {"name": "dragon-skin-10-medium", "incompressible": True}}
    with pytest.raises(ValueError, match=r"material\.stiffness_scale"):
        overrides.apply(case, {"material.stiffness_scale": -1.0})
    with pytest.raises(ValueError, match=r"load\.steps\.x"):
        overrides.apply({"load": {"steps": 3}}, {"load.steps.x": 1})


# ---------------------------------------------------------------- the results table


def test_store_round_trip_and_refuses_a_foreign_database(tmp_path):
    path = tmp_path / "r.sqlite"
    with StudyStore(path) as store:
        store.record("k1", 0, {"a.x": 1}, "done", {"m": 2.5}, None, 1.0, "w")
        store.record("k2", 1, {"a.x": 2}, "failed", {}, "ValueError: boom", 0.5, "w")
    with StudyStore(path) as again:
        assert again.done_keys() == {"k1"}
        rows = again.rows()
    assert [r["status"] for r in rows] == ["done", "failed"]
    assert rows[0]["metrics"] == {"m": 2.5} and rows[1]["error"] == "ValueError: boom"
    foreign = tmp_path / "foreign.sqlite"
    with sqlite3.connect(foreign) as db:
        db.execute("create table runs(id integer primary key, foo text)")
    with pytest.raises(ValueError, match="not a study results table"):
        StudyStore(foreign)


# ---------------------------------------------------------------- bad input, before any work


def test_bad_study_inputs_name_the_key_or_flag(tmp_path, capsys):
    path = _study(tmp_path, '[[parameter]]\nkey = "material.c10_mpa"\nvalues = [0.01, -1.0]\n')
    code, _, err = _run(["sweep", str(path), "--out", str(tmp_path / "o")], capsys)
    assert code == 2 and "study point 1" in err and "c10_mpa" in err
    assert not (tmp_path / "o" / "results.sqlite").exists()
    path = _study(tmp_path, '[[parameter]]\nkey = "load.steps"\nvalues = [2]\n', design="lhs")
    code, _, err = _run(["sweep", str(path), "--out", str(tmp_path / "o")], capsys)
    assert code == 2 and "samples" in err
    code, _, err = _run(["sweep", str(path), "--out", str(tmp_path / "o"), "--workers", "0"],
                        capsys)
    assert code == 2 and "--workers = 0" in err


# ---------------------------------------------------------------- real Dask execution


def _cylinder_closed_form(outer_mm: float, pressure_kpa: float) -> float:
    return inner_stretch("cylinder", pressure_kpa / 1000.0,
                         YeohCoefficients(0.011, 0.0002, 0.0), 5.0, outer_mm)


def test_local_cluster_two_workers_then_every_point_skipped(tmp_path, capsys):
    path = _study(tmp_path, '[[parameter]]\nkey = "geometry.outer_radius_mm"\n'
                            'values = [9.0, 10.0]\n[[parameter]]\nkey = "load.cavity_pressure_kpa"'
                            '\nvalues = [3.0, 5.0]\n')
    out = tmp_path / "o"
    code, first, err = _run(["sweep", str(path), "--out", str(out), "--workers", "2", "--json",
                        "--no-progress"], capsys)
    assert code == 0, err
    assert (first["points"], first["done"], first["failed"], first["skipped"]) == (4, 4, 0, 0)
    with StudyStore(out / "results.sqlite") as store:
        rows = store.rows()
    assert len({r["worker"] for r in rows}) == 2  # two worker processes shared the points
    for row in rows:
        outer = row["params"]["geometry.outer_radius_mm"]
        area = math.pi / 4.0 * (outer**2 - 25.0)
        assert row["metrics"]["silicone_volume_mm3"] == pytest.approx(area, rel=2e-3)
        exact = _cylinder_closed_form(outer, row["params"]["load.cavity_pressure_kpa"])
        # the hoop stretch peaks at the inner wall; quadrature points sit just inside it
        assert row["metrics"]["max_principal_stretch"] == pytest.approx(exact, rel=3e-2)
    assert Path(first["parquet"]).is_file() and first["plots"]
    code, second, _ = _run(["sweep", str(path), "--out", str(out), "--workers", "2", "--json",
                         "--no-progress"], capsys)
    assert code == 0 and (second["done"], second["skipped"]) == (0, 4)


def test_local_workers_keep_glibcs_adaptive_mmap_threshold():
    """Dask's nanny sets MALLOC_TRIM_THRESHOLD_ for its workers, which made the FEA assembly
    1.85x slower there; the study's local workers start without it, with the thread caps."""
    import dask
    import distributed  # noqa: F401  (registers the distributed config)

    from validation.sweep.engine import NANNY_ENV_DROPPED, dask_client

    assert "MALLOC_TRIM_THRESHOLD_" in dask.config.get("distributed.nanny.pre-spawn-environ")
    with dask_client(workers=1) as client:
        env = client.run(lambda: {k: os.environ.get(k) for k in
                                  ("MALLOC_TRIM_THRESHOLD_", "MKL_NUM_THREADS")})
    (worker_env,) = env.values()
    assert all(worker_env[k] is None for k in NANNY_ENV_DROPPED)
    assert worker_env["MKL_NUM_THREADS"] == "1"
    # and the caller's configuration is left as it was
    assert "MALLOC_TRIM_THRESHOLD_" in dask.config.get("distributed.nanny.pre-spawn-environ")


def test_a_failing_point_is_recorded_and_the_others_finish(tmp_path, capsys):
    # One Newton iteration per step can never meet the tolerance: the solver gives up and
    # says why; 25 iterations converge.
    path = _study(tmp_path, '[[parameter]]\nkey = "solver.max_newton_iterations"\n'
                            'values = [25, 1]\n')
    code, result, _ = _run(["sweep", str(path), "--out", str(tmp_path / "o"), "--workers", "2",
                         "--json", "--no-progress"], capsys)
    assert code == 1
    assert (result["done"], result["failed"]) == (1, 1)
    (failure,) = result["failures"]
    assert failure["params"] == {"solver.max_newton_iterations": 1}
    assert failure["error"].startswith("solve did not converge")


def _env() -> dict[str, str]:
    env = dict(os.environ)
    env["PYTHONPATH"] = str(ROOT) + os.pathsep + env.get("PYTHONPATH", "")
    env.update({"OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"})
    return env


def test_running_scheduler_and_worker_subprocesses(tmp_path, capsys):
    dask = [sys.executable, "-m", "distributed.cli.dask_scheduler"]
    sched_file = tmp_path / "scheduler.json"
    scheduler = subprocess.Popen(
        [*dask, "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
         "--scheduler-file", str(sched_file)], env=_env(), cwd=ROOT,
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    worker = None
    try:
        deadline = time.monotonic() + 60
        while not sched_file.exists() and time.monotonic() < deadline:
            time.sleep(0.2)
        address = json.loads(sched_file.read_text())["address"]
        assert address.startswith("tcp://127.0.0.1:")
        worker = subprocess.Popen(
            [sys.executable, "-m", "distributed.cli.dask_worker", address, "--nworkers", "1",
             "--nthreads", "1", "--no-dashboard"], env=_env(), cwd=ROOT,
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
        path = _study(tmp_path, '[[parameter]]\nkey = "load.cavity_pressure_kpa"\n'
                                'values = [2.0, 4.0]\n')
        code, result, err = _run(["sweep", str(path), "--out", str(tmp_path / "o"),
                                  "--scheduler", address, "--json", "--no-progress"], capsys)
        assert code == 0, err
        assert (result["done"], result["failed"]) == (2, 0)
    finally:
        for proc in (worker, scheduler):
            if proc is not None:
                os.killpg(proc.pid, signal.SIGTERM)
                try:
                    proc.wait(timeout=20)
                except subprocess.TimeoutExpired:
                    os.killpg(proc.pid, signal.SIGKILL)


def test_resume_after_kill_9_loses_only_the_points_in_flight(tmp_path):
    path = _study(tmp_path, '[[parameter]]\nkey = "load.cavity_pressure_kpa"\n'
                            'values = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]\n')
    out = tmp_path / "o"
    cmd = [sys.executable, "-m", "validation.cli", "sweep", str(path), "--out", str(out),
           "--workers", "1", "--no-progress", "--no-plots"]
    proc = subprocess.Popen(cmd, env=_env(), cwd=ROOT, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, start_new_session=True)
    table = out / "results.sqlite"
    done_before = 0
    try:
        deadline = time.monotonic() + 240
        while time.monotonic() < deadline and proc.poll() is None:
            if table.exists():
                with sqlite3.connect(table, timeout=10) as db:
                    try:
                        done_before = db.execute("select count(*) from points").fetchone()[0]
                    except sqlite3.OperationalError:  # schema not written yet
                        done_before = 0
                if done_before >= 2:
                    break
            time.sleep(0.2)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)  # the study and its cluster, at once
        proc.wait(timeout=30)
    assert done_before >= 2, "the study did not finish two points in time"
    with sqlite3.connect(table) as db:
        assert db.execute("pragma integrity_check").fetchone()[0] == "ok"
        kept = db.execute("select count(*) from points where status = 'done'").fetchone()[0]
    assert kept >= done_before
    again = subprocess.run([*cmd, "--json"], env=_env(), cwd=ROOT, capture_output=True,
                           text=True, timeout=600)
    assert again.returncode == 0, again.stderr
    result = json.loads(again.stdout)
    assert result["skipped"] == kept and result["done"] == 6 - kept and result["failed"] == 0
