"""The device's side of issue 9: set-point time (item 6), one controller (item 10), latch
inspection and reset (item 5), the device's rate kept (item 9), step response of the final
attempt (item 7), progress without a terminal (item 21)."""

from __future__ import annotations

import json
import subprocess
import sys
import time

import pytest

from hardware.host import CommandRefusedError, Rig
from hardware.plans import PlanParameters
from hardware.plans.analysis import step_response, unwrap_us
from hardware.plans.runner import run_protocol
from hardware.protocol import messages as m
from hardware.protocol import wire
from hardware.protocol.messages import encode
from hardware.recorder import EventRow, RunDatabase, SampleRow
from hardware.simulator.virtual_rig import VirtualRig
from tests.hardware.host_sim import events, simulator, simulator_process
from validation.cli import run

WRAP = 1 << 32


# -- item 6: the device reports when it applied a set-point ----------------------------------
def test_firmware_keeps_the_first_application_time_of_a_repeated_set_point():
    rig = VirtualRig()
    first = rig.send(m.SetPressure((10.0, 0.0, 0.0)))
    frames = rig.run(0.25)
    (ack1,) = [(h, a) for h, a in frames if isinstance(a, m.Ack) and a.acked_seq == first]
    repeat = rig.send(m.SetPressure((10.0, 0.0, 0.0)))  # the host lost ack1 and retried
    status_seq = rig.send(m.GetStatus())
    frames = rig.run(0.01)
    (ack2,) = [a for _, a in frames if isinstance(a, m.Ack) and a.acked_seq == repeat]
    (status,) = [s for _, s in frames if isinstance(s, m.Status)]
    assert not ack1[1].unchanged and ack2.unchanged
    assert status.request_seq == status_seq
    assert status.setpoint_seq == first and status.setpoint_t_us == ack1[0].t_us
    assert status.target_kpa == pytest.approx((10.0, 0.0, 0.0))
    rig.send(m.SetPressure((12.0, 0.0, 0.0)))  # a new target is a new application
    rig.send(m.GetStatus())
    frames = rig.run(0.01)
    (status,) = [s for _, s in frames if isinstance(s, m.Status)]
    assert status.setpoint_t_us > ack1[0].t_us + 250_000


def test_host_times_a_point_from_the_application_when_its_ack_is_lost(tmp_path):
    """The ACK of the first SET_PRESSURE is dropped on the link; the host's retry is answered
    ACK(UNCHANGED) about 250 ms later, and STATUS gives the time of the first try."""
    seen: dict[str, int] = {}
    with simulator(tmp_path) as server:
        inner = server.hal.tx_sink

        def sink(frame: bytes, to=None) -> None:
            header, msg = m.decode(frame)
            if isinstance(msg, m.Ack) and msg.acked_type == wire.SET_PRESSURE:
                if "dropped" not in seen:
                    seen["dropped"] = header.t_us
                    return
                seen.setdefault("retry", header.t_us)
            inner(frame, to)

        server.hal.tx_sink = sink
        with Rig(port_file=tmp_path / "port.txt") as rig:
            rig.set_pressure((10.0, 0.0, 0.0))
    assert (seen["retry"] - seen["dropped"]) % WRAP >= 200_000  # one command timeout later
    assert rig.last_applied_t_us == seen["dropped"] % WRAP


# -- item 10: one controller at a time ------------------------------------------------------
def test_firmware_lets_one_host_control_and_others_read():
    rig = VirtualRig()
    rig.send(m.SetPressure((5.0, 0.0, 0.0)))  # source 0 becomes the controller
    rig.run(0.01)
    other = 7
    rig.hal.feed(other, encode(m.SetPressure((0.0, 50.0, 0.0)), 40, 0)
                 + encode(m.GetStatus(), 41, 0))
    frames = rig.run(0.01)
    (nak,) = [n for _, n in frames if isinstance(n, m.Nak)]
    assert (nak.acked_seq, nak.reason) == (40, wire.NAK_NOT_CONTROLLER)
    (status,) = [s for _, s in frames if isinstance(s, m.Status)]
    assert status.controller == "other" and status.target_kpa[1] == 0.0
    # the controller goes silent: the watchdog vents and the device is free again; the
    # other host's frames did not keep the watchdog from venting
    for k in range(8):
        rig.hal.feed(other, encode(m.Heartbeat(), 50 + k, 0))
        rig.run(0.1)
    assert rig.firmware.watchdog_vent is not None and rig.firmware.controller is None
    rig.hal.feed(other, encode(m.SetPressure((0.0, 5.0, 0.0)), 60, 0))
    frames = rig.run(0.01)
    assert any(isinstance(a, m.Ack) and a.acked_seq == 60 for _, a in frames)
    assert rig.firmware.controller == other


def test_a_second_host_is_refused_while_a_run_holds_the_device(tmp_path):
    with simulator(tmp_path, tcp=True) as server:
        url = server.tcp.url
        with Rig(port_file=tmp_path / "port.txt") as holder:
            holder.set_pressure((10.0, 0.0, 0.0))
            with Rig(url) as intruder:
                with pytest.raises(CommandRefusedError, match="NOT_CONTROLLER"):
                    intruder.set_pressure((0.0, 50.0, 0.0))
                assert intruder.status().controller == "other"
            assert holder.status().controller == "you"
            with pytest.raises(RuntimeError, match="controlled by another host"):
                run_protocol("step", url, tmp_path / "r.db",
                             PlanParameters(max_kpa=20, dwell_s=0.2))
            assert max(server.hal.true_pressures_kpa()[1:]) < 1.0  # channel 1 untouched
        with RunDatabase(tmp_path / "r.db") as db:
            assert db.list_runs() == []  # refused before anything was recorded
        time.sleep(0.1)
        with Rig(url) as later:  # the holder closed its port: the device is free
            later.set_pressure((0.0, 5.0, 0.0))


# -- item 5: a latch during a point; inspect and reset it from the CLI ------------------------
def test_point_during_a_latch_is_not_done_and_the_latch_can_be_reset(tmp_path, capsys):
    port = str(tmp_path / "port.txt")
    db = tmp_path / "latch.db"
    with simulator(tmp_path, faults="stuck=0@1.0s", max_kpa=30.0) as server:
        code = run(["rig", "run", "step", "--port-file", port, "--db", str(db), "--max-kpa",
                    "30", "--step-to-kpa", "20", "--dwell-s", "1.2", "--no-progress"])
        err = capsys.readouterr().err
        assert code == 1, err
        assert "latched OVER_PRESSURE on channel 0" in err and "the point is not done" in err
        assert f"pasoro rig status --port-file {port} --reset-fault" in err
        assert "--resume 1" in err
        with RunDatabase(db) as d:
            (r,) = d.list_runs()
            assert r.exit_status == "fail"
            started = [e["detail"]["point"] for e in d.events(1, "point_start")]
            assert started[-1] not in d.completed_points(1)  # the latched point is not done
        assert run(["rig", "status", "--port-file", port, "--json"]) == 0
        status = json.loads(capsys.readouterr().out)
        assert status["latched"]["name"] == "OVER_PRESSURE"
        assert status["latched"]["channel"] == 0 and "fault_latched" in status["status"]
        server.hal.stick_valve(0, False)
        deadline = time.monotonic() + 10
        while max(server.hal.true_pressures_kpa()) > 25 and time.monotonic() < deadline:
            time.sleep(0.05)
        assert run(["rig", "status", "--port-file", port, "--reset-fault", "--json"]) == 0
        out = json.loads(capsys.readouterr().out)
        assert out["reset"] and out["latched"] is None
        assert out["was_latched"]["name"] == "OVER_PRESSURE"
        assert run(["rig", "run", "--port-file", port, "--db", str(db), "--resume", "1",
                    "--no-progress", "--json"]) == 0
        res = json.loads(capsys.readouterr().out)
    assert res["exit_status"] == "success" and res["points_done"] == res["points_total"] == 3
    done = [json.loads(d)["point"] for *_, d in events(db, 1, "point_done")]
    assert sorted(done) == [0, 1, 2]


# -- item 9: the device's rate is kept unless asked -------------------------------------------
def test_run_keeps_the_devices_rate_and_states_it(tmp_path):
    params = PlanParameters(max_kpa=10, dwell_s=0.8)
    with simulator_process(tmp_path, extra=["--rate-hz", "1000"]):
        res = run_protocol("step", None, tmp_path / "a.db", params,
                           port_file=tmp_path / "port.txt")
        assert res["rate_hz"] == 1000
        with RunDatabase(tmp_path / "a.db") as d:
            cfg = d.run(res["run_id"])["rig_config"]
        assert cfg["rate_hz"] == 1000 and cfg["rate_source"] == "device"
        # the window (last quarter of 0.8 s) holds ~200 samples at 1 kHz, ~40 at 200 Hz
        assert all(100 <= p["n"] <= 201 for p in res["points"]), res["points"]  # overruns: fewer
        res = run_protocol("step", None, tmp_path / "b.db", params,
                           port_file=tmp_path / "port.txt", rate_hz=200)
        assert res["rate_hz"] == 200
        assert all(20 <= p["n"] <= 41 for p in res["points"])


# -- item 7: step response from the final attempt, across the clock's wrap --------------------
def test_unwrap_us_is_monotonic_across_the_wrap():
    t = [WRAP - 2000, WRAP - 1000, 0, 1000]
    assert unwrap_us(t).tolist() == [WRAP - 2000, WRAP - 1000, WRAP, WRAP + 1000]


def test_step_response_uses_the_final_attempt_and_unwraps_the_clock(tmp_path):
    """Point 1 ramps 0 -> 20 kPa in 0.2 s from its final start, 0.1 s before the u32 clock
    wraps; an earlier, restarted attempt (40 kPa spikes) precedes it. A linear ramp over
    0.2 s has a 10-90 % rise time of exactly 0.16 s and no overshoot."""
    start = WRAP - 100_000
    rows, seq = [], 0

    def sample(t_us, p, point):
        nonlocal seq
        seq += 1
        return SampleRow(1000.0 + seq * 0.005, t_us % WRAP, seq, p, 0, 0, 80, 0, 0, 0, 0, 0,
                         9.8, 1, 1, 1, 0, 0, point=point)

    for k in range(100):  # point 0 at 0 kPa
        rows.append(sample(start - 2_000_000 + k * 5000, 0.0, 0))
    for k in range(100):  # the first attempt of point 1, cut short by a restart
        rows.append(sample(start - 1_000_000 + k * 5000, 40.0 if k % 2 else 0.0, 1))
    for k in range(200):  # the final attempt
        t = k * 0.005
        rows.append(sample(start + k * 5000, 20.0 * min(t / 0.2, 1.0), 1))
    with RunDatabase(tmp_path / "s.db") as db:
        run_id = db.create_run("step", {})
        db.insert_samples(run_id, rows)
        db.insert_events(run_id, [
            EventRow(1.0, "point_done", {"point": 0, "targets_kpa": [0, 0, 0],
                                         "start_t_us": (start - 2_000_000) % WRAP}),
            EventRow(2.0, "point_done", {"point": 1, "targets_kpa": [20, 0, 0],
                                         "start_t_us": start % WRAP}),
        ])
        (step,) = step_response(db, run_id)
    p = step["p1_kpa"]
    assert p["rise_time_s"] == pytest.approx(0.16, abs=1e-9)
    assert p["overshoot_percent"] == pytest.approx(0.0)
    assert p["settling_time_s"] == pytest.approx(0.2, abs=1e-9)


# -- item 21: progress also when stderr is not a terminal ------------------------------------
def test_long_rig_work_reports_progress_to_a_pipe(tmp_path):
    with simulator_process(tmp_path):
        proc = subprocess.run(
            [sys.executable, "-m", "validation.cli", "rig", "calibrate", "--port-file",
             str(tmp_path / "port.txt"), "--seconds", "0.6", "--out", str(tmp_path / "c.json")],
            capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    assert "[rest] 0.6/0.6" in proc.stderr  # a plain line, no terminal control codes
    assert "\x1b[" not in proc.stderr


def test_step_rise_is_measured_from_the_application_when_the_ack_is_lost(tmp_path):
    """Item 6 end to end: the ACK of point 1's SET_PRESSURE is lost; the point still starts at
    the device's application, its rise is labelled point 1, and the 20 kPa step at the
    100 kPa/s slew limit rises (10-90 %) in about 0.16 s plus the valve lag."""
    seen = {"n": 0}
    with simulator(tmp_path) as server:
        inner = server.hal.tx_sink

        def sink(frame: bytes, to=None) -> None:
            header, msg = m.decode(frame)
            if isinstance(msg, m.Ack) and msg.acked_type == wire.SET_PRESSURE \
                    and not msg.unchanged:
                seen["n"] += 1
                if seen["n"] == 2:
                    seen["dropped"] = header.t_us
                    return
            inner(frame, to)

        server.hal.tx_sink = sink
        res = run_protocol("step", None, tmp_path / "r.db",
                           PlanParameters(max_kpa=30, step_to_kpa=20, dwell_s=1.0),
                           port_file=tmp_path / "port.txt")
    assert res["points"][1]["start_t_us"] == seen["dropped"]
    up = res["step_response"][0]["p1_kpa"]
    assert 0.12 <= up["rise_time_s"] <= 0.35  # 0.0 when timed from the retry's ACK
