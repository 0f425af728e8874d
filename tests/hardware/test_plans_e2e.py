"""Every protocol end to end: simulator on a real pty -> host -> run database.

The measured pose is checked against the simulator's truth (the model's response at the
recorded pressures), which tests the IMU processing chain; resume and signal handling are
tested with the host as a real subprocess.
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

import pytest

from hardware.plans import PlanParameters, build_plan
from hardware.plans.runner import run_protocol
from hardware.recorder import RunDatabase
from hardware.simulator.response import ModelResponse
from tests.hardware.host_sim import events, gap_seqs, simulator, simulator_process

CASES = {
    "single-sweep": PlanParameters(max_kpa=20, step_kpa=10, dwell_s=0.4, groups=(2,)),
    "double-sweep": PlanParameters(max_kpa=20, step_kpa=10, dwell_s=0.4),
    "hold-sweep": PlanParameters(max_kpa=20, step_kpa=20, dwell_s=0.4, hold_kpa=(10, 20)),
    "step": PlanParameters(max_kpa=20, dwell_s=0.6, groups=(1, 3)),
    "blocked-force": PlanParameters(max_kpa=20, step_kpa=10, dwell_s=0.4, base_kpa=10,
                                    group_sets=((1,), (1, 2, 3))),
}

STORED_GROUPS = {"single-sweep": [2], "double-sweep": [1, 2], "hold-sweep": [1, 2],
                 "step": [1, 3], "blocked-force": []}


@pytest.fixture(scope="module")
def served(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("sim")
    with simulator_process(tmp, seed=7) as sim:
        yield sim, tmp


@pytest.mark.parametrize("protocol", list(CASES))
def test_protocol_runs_into_the_database(served, protocol):
    _sim, tmp = served
    db = tmp / f"{protocol}.db"
    params = CASES[protocol]
    res = run_protocol(protocol, None, db, params, port_file=tmp / "port.txt",
                       progress=False, note=f"test {protocol}")
    plan = build_plan(protocol, params)
    assert res["exit_status"] == "success", res["detail"]
    assert res["points_done"] == len(plan) and res["gaps"] == 0
    with RunDatabase(db) as d:
        meta = d.run(res["run_id"])
        assert meta["protocol"] == protocol and meta["note"] == f"test {protocol}"
        assert meta["firmware_version"].startswith("pasoro-fw")
        assert meta["protocol_version"] == 1
        assert PlanParameters.from_dict(meta["parameters"]) == params.resolved(protocol)
        # the groups the run really used, also where --groups was left at its default
        assert meta["parameters"]["groups"] == STORED_GROUPS[protocol]
        assert meta["calibration"]["version"] == 1
        assert meta["rig_config"]["host_max_kpa"] == params.max_kpa
    response = ModelResponse()
    for point, summary in zip(plan, res["points"], strict=True):
        assert summary["point"] == point.index and summary["n"] >= 10
        measured = (summary["p1_kpa"], summary["p2_kpa"], summary["p3_kpa"])
        # settled to the set-point (sensor noise 0.1 kPa, valve lag, 100 kPa/s slew)
        assert measured == pytest.approx(point.targets_kpa, abs=1.5)
        truth = math.degrees(response.evaluate(measured).alpha_rad)
        # uncalibrated accelerometer bias (<= 0.05 m/s^2 -> 0.3 deg) + filter lag
        assert summary["alpha_deg"] == pytest.approx(truth, abs=1.5)
    if protocol == "step":
        up, down = res["step_response"]
        for step in (up, down):
            for ch in ("p1_kpa", "p3_kpa"):  # the commanded channels
                m = step[ch]
                # 20 kPa at the 100 kPa/s slew limit: 10-90 % of the ramp takes 0.16 s,
                # plus the valve lag; settled (2 % band) within the dwell: about 0.4 s
                # nominally, later when a loaded machine delays the simulator's control
                # ticks (0.504 s seen at load 3), hence a 0.6 s dwell
                assert 0.15 <= m["rise_time_s"] <= 0.35 and m["settling_time_s"] < 0.6
            assert "p2_kpa" not in step and step["alpha_deg"]["rise_time_s"] > 0


def test_host_limit_above_the_device_limit_is_refused_and_records_no_run(served, capsys):
    """The simulator's firmware limit is 60 kPa (INFO); --max-kpa 100 must be refused as bad
    input (exit 2, one line) at the handshake, before a run is created."""
    from validation.cli import run

    _sim, tmp = served
    db = tmp / "refused.db"
    assert run(["rig", "run", "single-sweep", "--port-file", str(tmp / "port.txt"), "--db",
                str(db), "--max-kpa", "100", "--step-kpa", "50", "--dwell-s", "0.1",
                "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert "--max-kpa = 100 is not allowed: above the device's limit 60 kPa" in err
    assert "Traceback" not in err and err.count("\n") == 1
    with RunDatabase(db) as d:
        assert d.list_runs() == []
        assert d.conn.execute("SELECT COUNT(*) FROM samples").fetchone()[0] == 0
        assert d.conn.execute("SELECT COUNT(*) FROM events").fetchone()[0] == 0


def _host(args, tmp):
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    return subprocess.Popen([sys.executable, "-m", "validation.cli", "rig", "run", *args,
                             "--port-file", str(tmp / "port.txt"), "--json"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)


def _wait_points(db, n, timeout_s=90.0):  # a wait, not a bound: `pasoro` starts slowly under load
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if db.exists():
            with sqlite3.connect(db) as c:
                try:
                    k = c.execute("SELECT COUNT(*) FROM events WHERE kind='point_done'")
                    if k.fetchone()[0] >= n:
                        return
                except sqlite3.OperationalError:
                    pass
        time.sleep(0.05)
    raise AssertionError(f"{n} points not done within {timeout_s} s")


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_signal_aborts_vents_and_resume_completes_the_run(tmp_path, sig):
    with simulator(tmp_path, seed=8) as server:
        _signal_then_resume(server, tmp_path, sig)


def _signal_then_resume(server, tmp, sig):
    db = tmp / f"resume-{sig.name}.db"
    args = ["single-sweep", "--db", str(db), "--max-kpa", "20", "--step-kpa", "5",
            "--dwell-s", "0.3", "--no-progress"]
    proc = _host(args, tmp)
    _wait_points(db, 2)
    hal = server.hal
    n_log = len(hal.vent_log)
    t_signal_us = server.clock.now_us()
    proc.send_signal(sig)
    out, err = proc.communicate(timeout=90)
    assert proc.returncode == 130, err
    result = json.loads(out)
    assert result["exit_status"] == "abort"
    vented = {ch for t, ch, opened in hal.vent_log[n_log:] if opened and t >= t_signal_us}
    first_vent_us = min(t for t, ch, opened in hal.vent_log[n_log:] if opened)
    assert vented == {0, 1, 2} or all(c.vent_open for c in hal.channels)
    # the host vented, not the 500 ms watchdog
    assert (first_vent_us - t_signal_us) / 1000 < 400
    run_id = result["run_id"]
    with RunDatabase(db) as d:
        done_before = d.completed_points(run_id)
        assert d.run(run_id)["exit_status"] == "abort"
    assert 2 <= len(done_before) < 6
    # the summary after Ctrl-C/SIGTERM matches the database (issue 9 item 12)
    assert result["points_done"] == len(done_before)
    assert sorted(p["point"] for p in result["points"]) == sorted(done_before)

    proc = _host(["--db", str(db), "--resume", str(run_id), "--no-progress"], tmp)
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == 0, err
    result = json.loads(out)
    assert result["exit_status"] == "success" and result["points_done"] == 6
    done = [json.loads(d)["point"] for *_, d in events(db, run_id, "point_done")]
    assert sorted(done) == list(range(6))  # every point once: none repeated, none missing
    assert len(events(db, run_id, "resume")) == 1
    # No fault was injected and a pty holds (does not drop) what the host has not read, so
    # neither part of the run lost a frame; the resumed host's sequence tracking starts
    # afresh with its own connection, so the switch between the processes is no gap either.
    assert result["gaps"] == 0 and result["frames_lost"] == 0
    assert gap_seqs(db, run_id) == set()


def test_run_over_tcp_and_calibrate_then_use_the_calibration(tmp_path, capsys):
    """socket:// URL end to end; `pasoro rig calibrate` removes the IMU bias at rest."""
    from validation.cli import run

    force_csv = tmp_path / "force.csv"
    raw = [0, 1000, 2000, 3000]
    force_csv.write_text("sensor,raw,load_n\n" + "".join(
        f"{s},{r},{0.002 * r + 0.1 * s}\n" for s in (1, 2) for r in raw))
    with simulator_process(tmp_path, seed=9, extra=["--tcp", "0"]) as sim:
        assert sim.url and sim.url.startswith("socket://127.0.0.1:")
        cal = tmp_path / "cal.json"
        assert run(["rig", "calibrate", "--port", sim.url, "--seconds", "0.6",
                    "--straight-length-mm", "75", "--force-csv", str(force_csv),
                    "--force-degree", "1", "--out", str(cal), "--json"]) == 0
        out = json.loads(capsys.readouterr().out)
        assert out["samples"] >= 100
        assert out["force"][0]["coefficients"] == pytest.approx([0.1, 0.002])
        assert out["force"][2] is None
        db = tmp_path / "tcp.db"
        assert run(["rig", "run", "step", "--port", sim.url, "--db", str(db), "--max-kpa",
                    "10", "--dwell-s", "0.4", "--calibration", str(cal), "--no-progress",
                    "--json"]) == 0
        res = json.loads(capsys.readouterr().out)
    assert res["exit_status"] == "success" and res["gaps"] == 0
    reference = res["points"][0]  # 0 kPa: straight
    assert abs(reference["alpha_deg"]) < 0.15  # bias removed (uncalibrated: up to ~0.3 deg)
    assert reference["length_mm"] == pytest.approx(75.0, abs=3.0)  # 3 mm sensor resolution
    with RunDatabase(db) as d:
        stored = d.run(res["run_id"])["calibration"]
    assert stored["force"][0]["coefficients"] == pytest.approx([0.1, 0.002])
