"""Fault scenarios against the real simulator over a real pty, through the whole host.

Each asserts that nothing but the injected loss is lost (the simulator logs the device
sequence numbers every fault cost; the host's gap events must name exactly those), that
gaps are flagged as events, and that the valves vent within the watchdog time.
"""

from __future__ import annotations

import json
import time

import pytest

from hardware.host import CommandRefusedError, Rig
from hardware.plans import PlanParameters
from hardware.plans.runner import run_protocol
from hardware.protocol import wire
from hardware.protocol.messages import SetPressure
from hardware.simulator.server import DISCONNECT_DRAIN_S
from tests.hardware.host_sim import events, gap_seqs, sample_seqs, simulator_process

QUICK = PlanParameters(max_kpa=20, step_kpa=10, dwell_s=0.4)
#: watchdog timeout (500 ms) + two 1 ms control ticks of the firmware: what the device reports
VENT_BOUND_MS = 502.0
#: Measured on the simulator's wall clock the vent can come later by the simulator loop's
#: scheduling delay (a thread sharing the GIL with the host under test, or a process on a
#: loaded 2-core machine): allow 25 ms for that.
SCHEDULING_MARGIN_MS = 25.0
#: Disconnect scenario: down 0.7 s, longer than the 0.5 s watchdog plus the 50 ms drain
#: during which host frames still arrive, so the device must vent during the outage.
DISCONNECT_AT_S, DISCONNECT_S = 0.8, 0.7
HEARTBEAT_PERIOD_MS = 100.0


def _run(tmp_path, server, params=QUICK, **kw):
    return run_protocol("single-sweep", None, tmp_path / "runs.db", params,
                        port_file=tmp_path / "port.txt", progress=False, **kw)


def _received_span(db, run_id):
    seqs = sample_seqs(db, run_id)
    return seqs[0], seqs[-1]


def _injected_in(sim, lo, hi):
    return {s for s in sim.lost_seqs() if lo < s < hi}


def test_corrupt_and_drop_lose_exactly_the_injected_frames(tmp_path):
    with simulator_process(tmp_path, "corrupt=0.01,drop=0.01", seed=3) as sim:
        res = _run(tmp_path, sim)
    sim.stop()
    assert res["exit_status"] == "success"
    db = tmp_path / "runs.db"
    lo, hi = _received_span(db, res["run_id"])
    injected = _injected_in(sim, lo, hi)
    assert len(injected) >= 3  # the scenario really injected something (2 % of ~400 frames)
    assert gap_seqs(db, res["run_id"]) == injected
    # every frame that arrived intact is a recorded sample or a non-sample frame
    seqs = sample_seqs(db, res["run_id"])
    assert not set(seqs) & injected
    assert len(seqs) == len(set(seqs))
    assert res["link"]["decoder_errors"] >= sim.count("corrupt") - 2


@pytest.mark.parametrize("transport", ["pty", "tcp"])
def test_disconnect_reconnects_and_loses_only_the_outage(tmp_path, transport):
    extra = ["--tcp", "0"] if transport == "tcp" else []
    spec = f"disconnect={DISCONNECT_S}@{DISCONNECT_AT_S}s"
    with simulator_process(tmp_path, spec, seed=4, extra=extra) as sim:
        if transport == "tcp":
            res = run_protocol("single-sweep", sim.url, tmp_path / "runs.db", QUICK,
                               progress=False)
        else:
            res = _run(tmp_path, sim)
    sim.stop()
    db = tmp_path / "runs.db"
    run_id = res["run_id"]
    assert res["exit_status"] == "success"
    assert res["link"]["reconnects"] == 1
    assert events(db, run_id, "disconnect") and events(db, run_id, "reconnect")
    outage = sorted({s for e in sim.events if e["kind"] == "disconnect" for s in e["lost_seqs"]})
    lost = gap_seqs(db, run_id)
    ((a, b, _),) = [g for g in events(db, run_id, "gap")]
    # The one gap covers the outage. It may start a few frames early (written into the pty's
    # kernel buffer, unread when the simulator closed it) and extend past it by the frames
    # sent after re-opening the pty and before the host re-opened it: the simulator does not
    # log either kind as injected.
    assert outage[0] - 5 <= a <= outage[0] and set(outage) <= lost
    # back-off <= 0.1 s + handshake; 0.3 s leaves room for a loaded CI machine
    assert b - outage[-1] < 0.3 * 200
    # the point interrupted by the outage was held again in full, once (issue 9 item 11:
    # the reconnect and the device's CLEARED are one outage)
    restarts = [d for *_, d in events(db, run_id, "note") if "restart" in json.loads(d)]
    assert len(restarts) == 1
    assert len(events(db, run_id, "point_done")) == res["points_total"]
    # The device vented on lost heartbeats, within 500 ms (+ ticks + scheduling) of the
    # last host frame and during the outage. Its FAULT(HEARTBEAT_LOST) frame went out while
    # the link was down (lost with the outage), so the simulator's log gives the time ...
    (vent,) = sim.watchdog_vents
    assert 500.0 <= vent["since_host_ms"] <= VENT_BOUND_MS + SCHEDULING_MARGIN_MS
    last_host_s = vent["t_s"] - vent["since_host_ms"] / 1000
    # no host frame got through after the cut (the link drains for 50 ms, then closes) ...
    assert last_host_s <= DISCONNECT_AT_S + DISCONNECT_DRAIN_S + SCHEDULING_MARGIN_MS / 1000
    # ... and the vent came before the link was back
    assert vent["t_s"] < DISCONNECT_AT_S + DISCONNECT_S
    # ... and the host saw the device report it: FAULT(CLEARED, value HEARTBEAT_LOST) on the
    # first host frame after the reconnect.
    faults = [json.loads(d) for *_, d in events(db, run_id, "fault")]
    assert [(f["code"], f["value"]) for f in faults] == [
        (wire.FAULT_CLEARED, wire.FAULT_HEARTBEAT_LOST)]


def test_stall_holds_bytes_device_vents_and_point_is_repeated(tmp_path):
    with simulator_process(tmp_path, "stall=0.8@0.9s", seed=5) as sim:
        res = _run(tmp_path, sim, PlanParameters(max_kpa=20, step_kpa=10, dwell_s=0.6))
    db = tmp_path / "runs.db"
    run_id = res["run_id"]
    assert res["exit_status"] == "success"
    assert gap_seqs(db, run_id) == set()  # a stall delays, it does not lose
    faults = [json.loads(d) for *_, d in events(db, run_id, "fault")]
    lost = [f for f in faults if f["code"] == wire.FAULT_HEARTBEAT_LOST]
    assert len(lost) == 1
    assert 500.0 <= lost[0]["value"] <= VENT_BOUND_MS + SCHEDULING_MARGIN_MS
    # HEARTBEAT_LOST and its CLEARED are one vent: the point restarts once (item 11)
    restarts = [d for *_, d in events(db, run_id, "note") if "restart" in json.loads(d)]
    assert len(restarts) == 1
    assert len(events(db, run_id, "point_done")) == res["points_total"]


def test_heartbeat_loss_vents_within_500_ms(tmp_path):
    """The device reports, in FAULT(HEARTBEAT_LOST).value, the ms since the last host frame
    at the moment it vented; SAMPLE's valve bits show the vents open right after."""
    with simulator_process(tmp_path), \
            Rig(port_file=tmp_path / "port.txt", restore_setpoint=False) as rig:
        rig.set_pressure((15.0, 0.0, 0.0))
        time.sleep(0.4)
        assert rig.last_sample.valve_bits >> wire.VALVE_VENT_BIT & 0x01 == 0  # inflating
        rig.pause_heartbeat()
        time.sleep(0.8)
        (fault,) = [f for f in rig.faults if f.code == wire.FAULT_HEARTBEAT_LOST]
        since_last_frame_ms = fault.value
        assert 500.0 <= since_last_frame_ms <= VENT_BOUND_MS + SCHEDULING_MARGIN_MS
        # heartbeats count as lost from the first one that did not come
        assert since_last_frame_ms - HEARTBEAT_PERIOD_MS <= 500.0
        sample = rig.last_sample
        assert sample.valve_bits >> wire.VALVE_VENT_BIT & 0x07 == 0x07  # all vents open
        assert sample.status_bits & wire.STATUS_HEARTBEAT_LOST
        assert max(sample.pressure_kpa) < 5.0  # and the pressure is gone
        rig.pause_heartbeat(False)


def test_failed_sensor_is_an_event_and_loses_no_samples(tmp_path):
    with simulator_process(tmp_path, "sensor=distance@0.3s") as sim:
        res = _run(tmp_path, sim, PlanParameters(max_kpa=10, step_kpa=10, dwell_s=0.8))
    sim.stop()
    db = tmp_path / "runs.db"
    run_id = res["run_id"]
    assert res["exit_status"] == "success"
    assert gap_seqs(db, run_id) == set() == sim.lost_seqs()
    faults = [json.loads(d) for *_, d in events(db, run_id, "fault")]
    assert {"code": wire.FAULT_SENSOR_FAILED, "channel": wire.SENSOR_DISTANCE} in [
        {"code": f["code"], "channel": f["channel"]} for f in faults]
    import sqlite3

    with sqlite3.connect(db) as c:
        late = c.execute("SELECT distance_mm, length_mm, alpha_deg, status_bits FROM samples "
                         "WHERE run_id=? ORDER BY rowid DESC LIMIT 20", (run_id,)).fetchall()
    # NaN distance is stored as NULL; the pose from the IMU keeps coming
    assert all(d is None and length is None and a is not None and s & wire.STATUS_DISTANCE_FAILED
               for d, length, a, s in late)


def test_over_pressure_refused_by_host_clamped_and_latched_by_firmware(tmp_path):
    with simulator_process(tmp_path, "stuck=0@1.0s", extra=["--max-kpa", "30"]), \
            Rig(port_file=tmp_path / "port.txt", max_kpa=25) as rig:
        with pytest.raises(ValueError, match="channel 0 = 26 kPa is not allowed: 0 to 25"):
            rig.set_pressure((26, 0, 0))
        # a raw frame bypassing the host check: the firmware clamps to its own 30 kPa
        ack = rig.command(SetPressure((80.0, 0.0, 0.0)))
        assert ack.clamped
        time.sleep(0.7)
        assert max(rig.last_sample.pressure_kpa) <= 30.0 + 1.0  # noise of the sensor
        time.sleep(0.8)  # valve 0 sticks open at 1.0 s: over-pressure latches
        faults = [f.code for f in rig.faults]
        assert wire.FAULT_OVER_PRESSURE in faults
        with pytest.raises(CommandRefusedError, match="FAULT_LATCHED"):
            rig.set_pressure((5.0, 0.0, 0.0))
        assert rig.last_sample.status_bits & wire.STATUS_FAULT_LATCHED


def test_property_no_command_sequence_exceeds_the_maximum(tmp_path):
    """Hypothesis: bursts of raw SET_PRESSURE frames (no host check, no pause, values far
    above the limit, negative, NaN) never make a measured pressure exceed max_kpa (plus 6
    sigma of the 0.1 kPa sensor noise); host-checked calls above the limit never go out."""
    from hypothesis import HealthCheck, given, settings
    from hypothesis import strategies as st

    max_kpa = 20.0
    value = st.one_of(st.floats(-50, 200), st.just(float("nan")), st.just(max_kpa))
    burst = st.lists(st.tuples(value, value, value), min_size=1, max_size=25)
    peak = []

    def on_sample(t, header, s):
        peak.append(max(s.pressure_kpa))

    with simulator_process(tmp_path, extra=["--max-kpa", str(max_kpa), "--rate-hz", "1000"]), \
            Rig(port_file=tmp_path / "port.txt", on_sample=on_sample) as rig:

        @settings(max_examples=12, deadline=None,
                  suppress_health_check=[HealthCheck.function_scoped_fixture])
        @given(burst)
        def check(commands):
            for targets in commands:
                if all(0 <= v <= max_kpa for v in targets):
                    rig.set_pressure(targets)
                else:
                    with pytest.raises(ValueError, match="is not allowed"):
                        rig.set_pressure(targets)
                    rig._send(SetPressure(targets), None)  # the raw frame, no ACK wait
            time.sleep(0.15)

        check()
        rig.set_pressure((max_kpa,) * 3)
        time.sleep(0.6)  # the final, sustained request at the limit
    assert len(peak) > 1000
    assert max_kpa - 1.0 <= max(peak) <= max_kpa + 0.6  # reached the limit, never beyond


def test_outage_beyond_the_reconnect_budget_fails_the_run_and_resume_completes(tmp_path,
                                                                              capsys):
    """A disconnect (1.5 s) longer than the reconnect budget (4 attempts, ~0.25 s): the run
    fails mid-way (exit 1, ``fail``, points kept); once the device is back ``--resume``
    runs the remaining points only."""
    import os
    import sqlite3

    from validation.cli import run

    db = tmp_path / "runs.db"
    port_file = str(tmp_path / "port.txt")
    with simulator_process(tmp_path, "disconnect=1.5@1.3s", seed=6) as sim:
        code = run(["rig", "run", "single-sweep", "--port-file", port_file, "--db", str(db),
                    "--max-kpa", "30", "--step-kpa", "10", "--dwell-s", "0.4",
                    "--reconnect-attempts", "4", "--no-progress"])
        err = capsys.readouterr().err
        assert code == 1, err
        assert "4 reconnect attempts failed" in err and "Traceback" not in err
        with sqlite3.connect(db) as c:
            ((run_id, status),) = c.execute("SELECT id, exit_status FROM runs").fetchall()
        assert status == "fail"
        done_before = {json.loads(d)["point"] for *_, d in events(db, run_id, "point_done")}
        assert 1 <= len(done_before) < 5  # failed mid-run, completed points kept
        pty_link = sim.port_file.read_text().strip()
        deadline = time.monotonic() + 10
        while not os.path.exists(pty_link):  # the simulator reopens the pty after 1.5 s
            assert time.monotonic() < deadline, "simulator did not reopen its pty"
            time.sleep(0.05)
        assert run(["rig", "run", "--resume", str(run_id), "--port-file", port_file, "--db",
                    str(db), "--no-progress", "--json"]) == 0
        res = json.loads(capsys.readouterr().out)
    assert res["exit_status"] == "success" and res["points_done"] == res["points_total"] == 5
    done = [json.loads(d)["point"] for *_, d in events(db, run_id, "point_done")]
    assert sorted(done) == list(range(5))  # each point exactly once over both attempts
    assert {p["point"] for p in res["points"]} == set(range(5)) - done_before

