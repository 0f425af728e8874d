"""End to end over a real pseudo-terminal (and TCP): the simulator in a subprocess, a pyserial
host in the test. Fault scenarios check that the host lost exactly the injected frames."""

from __future__ import annotations

import itertools
import json
import math
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

serial = pytest.importorskip("serial")

from hardware.protocol import messages as m  # noqa: E402
from hardware.protocol import wire  # noqa: E402
from hardware.protocol.framing import FrameDecoder  # noqa: E402

REPO = Path(__file__).resolve().parents[2]


class SimProcess:
    """``pasoro rig simulate`` as a real subprocess; stderr JSON lines collected live."""

    def __init__(self, tmp_path: Path, *args: str) -> None:
        self.port_file = tmp_path / "port.txt"
        cmd = [
            sys.executable,
            "-m",
            "validation.cli",
            "rig",
            "simulate",
            "--json",
            "--port-file",
            str(self.port_file),
            *args,
        ]
        env = dict(os.environ, PYTHONPATH=str(REPO))
        self.proc = subprocess.Popen(
            cmd, cwd=REPO, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
        )
        self.events: list[dict] = []
        self._reader = threading.Thread(target=self._read_stderr, daemon=True)
        self._reader.start()
        deadline = time.monotonic() + 20
        while not self.port_file.exists():
            if self.proc.poll() is not None or time.monotonic() > deadline:
                raise RuntimeError(f"simulator did not start: {self.proc.stderr.read()}")
            time.sleep(0.02)
        self.port = self.port_file.read_text().strip()

    def _read_stderr(self) -> None:
        for line in self.proc.stderr:
            try:
                self.events.append(json.loads(line))
            except json.JSONDecodeError:
                self.events.append({"text": line})

    def stop(self, signum: int = signal.SIGTERM) -> dict:
        self.proc.send_signal(signum)
        out, _ = self.proc.communicate(timeout=20)
        self._reader.join(timeout=5)
        assert self.proc.returncode == 0, out
        return json.loads(out)

    def faults(self, kind: str) -> list[dict]:
        return [e for e in self.events if e.get("event") == "fault" and e["kind"] == kind]


class Host:
    """A minimal pyserial host: frames with arrival order, heartbeats, reopen on disconnect."""

    def __init__(self, port: str) -> None:
        self.port = port
        self.seq = 0
        self.frames = []
        self.decoder = FrameDecoder()
        self.reconnects = 0
        self._open()

    def _open(self) -> None:
        deadline = time.monotonic() + 5
        while True:
            try:
                self.link = serial.Serial(self.port, timeout=0.01)
                break
            except (serial.SerialException, OSError):
                if time.monotonic() > deadline:
                    raise
                time.sleep(0.02)
        self.link.reset_input_buffer()
        self.decoder = FrameDecoder()  # a fresh link starts a fresh stream

    def send(self, msg) -> int:
        seq = self.seq
        self.link.write(m.encode(msg, seq, int(time.monotonic() * 1e6)))
        self.seq += 1
        return seq

    def pump(self, duration_s: float, heartbeat_s: float | None = 0.1) -> None:
        end = time.monotonic() + duration_s
        last_hb = 0.0
        while time.monotonic() < end:
            try:
                data = self.link.read(65536)
                if heartbeat_s and time.monotonic() - last_hb >= heartbeat_s:
                    self.send(m.Heartbeat())
                    last_hb = time.monotonic()
            except (serial.SerialException, OSError):
                self.link.close()
                self.reconnects += 1
                self._open()
                continue
            for frame in self.decoder.feed(data):
                self.frames.append(frame)
            self.errors = self.decoder.errors

    def messages(self, cls):
        return [(f, m.decode_frame(f)) for f in self.frames if f.msg_type == cls.TYPE]

    def close(self) -> None:
        self.link.close()


def test_pty_exchange_hello_set_pressure_samples(tmp_path):
    sim = SimProcess(tmp_path, "--rate-hz", "1000", "--seed", "1")
    try:
        host = Host(sim.port)
        hello = host.send(m.Hello())
        target = host.send(m.SetPressure((30.0, 10.0, 0.0)))
        host.pump(2.0)
        acks = [msg for _, msg in host.messages(m.Ack)]
        assert m.Ack(hello, wire.HELLO, 0) in acks and m.Ack(target, wire.SET_PRESSURE, 0) in acks
        ((_, info),) = host.messages(m.Info)
        assert info.protocol_version == wire.PROTOCOL_VERSION and info.max_kpa == 60.0
        assert "simulator" in info.firmware_version
        seqs = [f.seq for f in host.frames]
        assert seqs == list(range(seqs[0], seqs[0] + len(seqs)))  # contiguous, nothing lost
        samples = [msg for _, msg in host.messages(m.Sample)]
        assert len(samples) >= 1800  # 1 kHz for 2 s
        stamps = [f.t_us for f, _ in host.messages(m.Sample)]
        assert {b - a for a, b in itertools.pairwise(stamps)} == {1000}
        # The PI integral removes the valve gain error (gains in [0.95, 1]).
        assert samples[-1].pressure_kpa[0] == pytest.approx(30.0, abs=0.5)
        assert samples[-1].pressure_kpa[1] == pytest.approx(10.0, abs=0.5)
        sent = host.seq
        host.close()
    finally:
        summary = sim.stop(signal.SIGINT)  # Ctrl-C stops it cleanly, with its summary
    assert summary["host_frames_received"] == sent
    assert summary["host_frame_errors"] == 0
    assert summary["lost_frames_injected"] == 0


def test_fault_scenario_loses_exactly_the_injected_frames(tmp_path):
    faults = "drop=0.004,corrupt=0.004,sensor=distance@0.5s,stall=1.0@2.0s,disconnect=0.4@4.0s"
    sim = SimProcess(tmp_path, "--rate-hz", "500", "--seed", "7", "--faults", faults)
    try:
        host = Host(sim.port)
        host.send(m.Hello())
        host.send(m.SetPressure((20.0, 20.0, 20.0)))
        host.pump(5.5)
        host.close()
    finally:
        summary = sim.stop()
    assert host.reconnects >= 1
    injected = set()
    for e in sim.faults("drop") + sim.faults("corrupt"):
        injected.add(e["seq"])
    disconnects = sim.faults("disconnect")
    other_events = [e for e in sim.events if e.get("kind") not in ("drop", "corrupt")]
    assert len(disconnects) == 1, other_events
    disconnect = disconnects[0]
    injected |= set(disconnect["lost_seqs"])
    assert disconnect["lost_frames"] >= 150  # 0.4 s at 500 Hz + the cut-off queue
    received = {f.seq for f in host.frames}
    first, last = min(received), max(received)
    missing = set(range(first, last + 1)) - received
    assert missing == {s for s in injected if first <= s <= last}
    assert summary["faults_injected"]["stall"] == 1
    # A FAULT frame can be one of the injected losses: its sequence number depends on timing
    faults_lost = sum(e.get("type") == "FAULT" for e in sim.faults("drop") + sim.faults("corrupt"))
    assert all(e.get("type") for e in sim.faults("drop") + sim.faults("corrupt"))
    codes = [msg.code for _, msg in host.messages(m.Fault)]
    expected = (wire.FAULT_SENSOR_FAILED, wire.FAULT_HEARTBEAT_LOST)
    assert sum(code not in codes for code in expected) <= faults_lost, (codes, faults_lost)
    # The stall held the heartbeats: the device vented 500 ms after the last one it got.
    lost = [msg for _, msg in host.messages(m.Fault) if msg.code == wire.FAULT_HEARTBEAT_LOST]
    # Wall-clock run on a shared CPU (load 5 delays the simulator's loop by tens of ms): the
    # vent must not come early; the exact 500-501 ms bound is tested on the virtual clock in
    # test_firmware.py.
    assert all(500.0 <= f.value <= 650.0 for f in lost)
    vented_after = [
        s for f, s in host.messages(m.Sample) if s.status_bits & wire.STATUS_HEARTBEAT_LOST
    ]
    assert vented_after and all(s.valve_bits & 0x38 == 0x38 for s in vented_after)
    failed = [msg for _, msg in host.messages(m.Fault) if msg.code == wire.FAULT_SENSOR_FAILED]
    assert [(f.channel) for f in failed] in ([wire.SENSOR_DISTANCE], [] if faults_lost else None)
    late = [s for _, s in host.messages(m.Sample)][-100:]
    assert all(math.isnan(s.distance_mm) for s in late)


def test_tcp_endpoint_and_in_process_cli(tmp_path, capsys):
    from hardware.simulator.response import ModelResponse
    from hardware.simulator.server import SimulatorServer

    server = SimulatorServer(ModelResponse(), tcp_port=0, log_stream=False)
    thread = threading.Thread(target=server.serve, daemon=True)
    thread.start()
    try:
        link = serial.serial_for_url(server.tcp.url, timeout=0.05)
        link.write(m.encode(m.Hello(), 0, 0))
        decoder, infos = FrameDecoder(), []
        end = time.monotonic() + 3
        while not infos and time.monotonic() < end:
            infos = [f for f in decoder.feed(link.read(4096)) if f.msg_type == wire.INFO]
        link.close()
    finally:
        server.stop()
        thread.join(timeout=5)
    assert infos and m.decode_frame(infos[0]).protocol_version == 1

    from validation.cli import run

    code = run(
        ["rig", "simulate", "--port-file", str(tmp_path / "p"), "--duration-s", "0.3", "--json"]
    )
    out = json.loads(capsys.readouterr().out)
    assert code == 0
    assert out["frames_sent"] == pytest.approx(60, abs=3)  # 200 Hz for 0.3 s
    assert not (tmp_path / "p").exists()  # the port file goes away with the simulator
    assert run(["rig", "simulate", "--tcp", "70000"]) == 2
    assert "--tcp = 70000 is not allowed" in capsys.readouterr().err


def test_cli_with_a_response_table_and_a_bad_one(tmp_path, capsys):
    from validation.cli import run

    table = tmp_path / "table.csv"
    table.write_text(
        "p0_kpa,p1_kpa,p2_kpa,alpha_deg,theta_deg,length_mm\n0,0,0,0,0,75\n40,0,0,60,0,105\n"
    )
    code = run(["rig", "simulate", "--port-file", str(tmp_path / "p"), "--response-table",
                str(table), "--duration-s", "0.2", "--json"])
    assert code == 0
    assert json.loads(capsys.readouterr().out)["response"] == str(table)
    table.write_text("p0_kpa,alpha_deg\n0,0\n")
    code = run(["rig", "simulate", "--port-file", str(tmp_path / "p"), "--response-table",
                str(table)])
    assert code == 2
    assert "missing column(s) ['p1_kpa', 'p2_kpa'" in capsys.readouterr().err
    assert not (tmp_path / "p").exists()  # refused before anything was opened


@pytest.mark.parametrize(("values", "message"), [
    (["0", "0", "0.2"], "--fixture-base-kpa = [0.0, 0.0, 0.2] is not allowed: at least one "
                        "pressure > 0.5 kPa"),
    (["70", "0", "0"], "--fixture-base-kpa = [70.0, 0.0, 0.0] is not allowed: each "
                       "0..--max-kpa (60 kPa)"),
    (["-1", "0", "0"], "--fixture-base-kpa[0] = -1.0 is not allowed"),
])
def test_cli_fixture_base_is_checked_before_anything_opens(tmp_path, capsys, values, message):
    from validation.cli import run

    code = run(["rig", "simulate", "--port-file", str(tmp_path / "p"), "--fixture-base-kpa",
                *values, "--duration-s", "0.2"])
    assert code == 2
    assert message in capsys.readouterr().err
    assert not (tmp_path / "p").exists()
