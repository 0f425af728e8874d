"""Rig link benchmark: sustained sample stream and command round trips (issue 4).

Run: ``pasoro rig bench [--seconds 60] [--rate-hz 1000] [--round-trips 500] [--json]``. The
simulator runs as a separate process, so the host CPU measured here (``resource.getrusage`` of
this process: reader, delivery, heartbeat and recorder threads) is the host's alone.

1. Stream: the full host pipeline (``Rig`` -> processing -> ``SampleWriter`` into a
   temporary run database) at ``rate_hz`` over the pseudo-terminal for ``seconds``; lost
   frames from the device sequence numbers, device overruns from the SAMPLE status bits.
   Peer, measured in the same run on the same stream: a bare pyserial read loop that only
   counts frame delimiters (the least work any host can do), for ``min(seconds, 15)`` s.
2. Round trip: SET_PRESSURE -> ACK over the pty and over TCP loopback while the stream
   runs; median and p99 in ms (TCP / pty ratio reported).
"""

from __future__ import annotations

import json
import os
import resource
import socket
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def _cpu_s() -> float:
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def _free_tcp_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def start_simulator(tmp: Path, tcp_port: int | None = None, extra: dict | None = None,
                    timeout_s: float = 20.0) -> tuple[subprocess.Popen, Path]:
    """Start the simulator in a subprocess (``hardware.simulator.serve``); return it and its
    port file. ``extra``: more :class:`hardware.spec.SimulateSpec` fields."""
    port_file = tmp / "port.txt"
    spec = {"port_file": str(port_file), "tcp": tcp_port, **(extra or {})}
    cmd = [sys.executable, "-m", "hardware.simulator.serve", json.dumps(spec)]
    with open(tmp / "sim.log", "w") as log:  # the child keeps its own copy of the fd
        proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=log)
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if port_file.exists() and port_file.read_text().strip():
            return proc, port_file
        if proc.poll() is not None:
            raise RuntimeError(f"simulator exited ({proc.returncode}): "
                               f"{(tmp / 'sim.log').read_text()[-500:]}")
        time.sleep(0.05)
    proc.kill()
    raise RuntimeError(f"simulator did not write {port_file} within {timeout_s} s")


def stop_simulator(proc: subprocess.Popen) -> None:
    proc.terminate()
    try:
        proc.wait(10)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()


def _round_trips(rig, n: int, warmup: int = 20) -> dict:
    """SET_PRESSURE -> ACK times in ms (after ``warmup`` untimed ones: the device was just
    switched to the stream rate and the host's caches and threads are cold)."""
    for i in range(warmup):
        rig.set_pressure((1.0 if i % 2 else 0.0, 0.0, 0.0))
    times = []
    for i in range(n):
        target = (1.0 if i % 2 else 0.0, 0.0, 0.0)
        t0 = time.perf_counter()
        rig.set_pressure(target)
        times.append((time.perf_counter() - t0) * 1e3)
    times.sort()
    return {
        "n": n,
        "warmup": warmup,
        "median_ms": statistics.median(times),
        "p99_ms": times[min(n - 1, int(0.99 * n))],
        "max_ms": times[-1],
    }


def _stream_full(port_file: Path, seconds: float, rate_hz: int, tmp: Path, progress,
                 result: dict):
    from hardware.host.acquisition import Acquisition
    from hardware.host.device import Rig
    from hardware.processing.calibration import RigCalibration
    from hardware.recorder.database import RunDatabase
    from hardware.recorder.writer import SampleWriter

    db_path = tmp / "bench.db"
    db = RunDatabase(db_path)
    run_id = db.create_run("benchmark", {"rate_hz": rate_hz, "seconds": seconds})
    writer = SampleWriter(db_path, run_id)
    acq = Acquisition(writer, RigCalibration())
    overruns = 0
    measuring = False

    stamps: list[int] = []  # device times (u32 us) of the measured samples: first, last

    def on_sample(host_time, header, s):
        nonlocal overruns
        if s.status_bits & 0x20:
            overruns += 1
        if measuring:
            stamps[1:] = [header.t_us] if stamps else []
            if not stamps:
                stamps.append(header.t_us)
        acq.on_sample(host_time, header, s)

    rig = Rig(port_file=port_file, on_sample=on_sample, on_event=acq.on_event)
    rig.connect()
    rig.set_rate(rate_hz)
    time.sleep(0.5)  # let the new rate settle before measuring
    lost0, recv0, n0 = rig.sequence.lost, rig.sequence.received, acq.samples
    measuring = True
    cpu0, wall0 = _cpu_s(), time.perf_counter()
    _wait_with_progress(seconds, progress, lambda: f"{acq.samples - n0} samples, "
                        f"{rig.sequence.lost - lost0} lost")
    cpu, wall = _cpu_s() - cpu0, time.perf_counter() - wall0
    measuring = False
    span_s = ((stamps[-1] - stamps[0]) % (1 << 32)) / 1e6 if len(stamps) == 2 else 0.0
    stats = result["stream_pty"] = {
        "seconds": wall,
        "samples": acq.samples - n0,
        "frames_received": rig.sequence.received - recv0,
        "frames_lost": rig.sequence.lost - lost0,
        "device_overruns": overruns,
        "decoder_errors": rig.decoder.errors,
        "rate_measured_hz": (acq.samples - n0) / wall,
        # on the device's clock: what the device sent, not when a loaded host got it
        "rate_device_hz": (acq.samples - n0 - 1) / span_s if span_s else None,
        "host_cpu_percent": 100.0 * cpu / wall,
    }
    try:
        rtt = _round_trips(rig, 200)
    finally:
        rig.close()
        writer.close()
        stats["samples_committed"] = db.list_runs()[0].samples
        db.close()
    return stats, rtt


def _stream_peer(port_file: Path, seconds: float) -> dict:
    import serial

    port = serial.serial_for_url(port_file.read_text().strip(), timeout=0.02)
    port.reset_input_buffer()
    frames = 0
    cpu0, wall0 = _cpu_s(), time.perf_counter()
    end = wall0 + seconds
    while time.perf_counter() < end:
        frames += port.read(max(1, port.in_waiting)).count(b"\x00")
    cpu, wall = _cpu_s() - cpu0, time.perf_counter() - wall0
    port.close()
    return {"seconds": wall, "frames": frames, "host_cpu_percent": 100.0 * cpu / wall}


def _wait_with_progress(seconds: float, progress, status) -> None:
    t0 = time.perf_counter()
    while (elapsed := time.perf_counter() - t0) < seconds:
        if progress is not None:
            progress("stream", round(elapsed, 1), seconds, status())
        time.sleep(min(0.25, max(0.0, seconds - elapsed)))
    if progress is not None:
        progress("stream", seconds, seconds, status())


def run_benchmark(seconds: float = 60.0, rate_hz: int = 1000, round_trips: int = 500,
                  progress=None) -> dict:
    """Run both parts; return the figures (see module docstring).

    A part that fails does not lose the others: the result then carries ``error`` (the
    failure) and ``ok: False`` beside every figure measured before it.
    """
    if not 1.0 <= seconds <= 3600:
        raise ValueError(f"seconds = {seconds} is not allowed: 1 to 3600 s")
    if not 1 <= rate_hz <= 1000:
        raise ValueError(f"rate_hz = {rate_hz} is not allowed: 1 to 1000 Hz")
    if not 10 <= round_trips <= 100_000:
        raise ValueError(f"round_trips = {round_trips} is not allowed: 10 to 100000")
    from hardware.host.device import Rig

    result: dict = {"problem": {"rate_hz": rate_hz, "seconds": seconds,
                                "round_trips": round_trips, "cpu_count": os.cpu_count(),
                                "load_average": os.getloadavg()}}
    with tempfile.TemporaryDirectory(prefix="pasoro-bench-") as tmpdir:
        tmp = Path(tmpdir)
        tcp_port = _free_tcp_port()
        proc, port_file = start_simulator(tmp, tcp_port)
        try:
            stream, _ = _stream_full(port_file, seconds, rate_hz, tmp, progress, result)
            result["peer_bare_read_pty"] = peer = _stream_peer(port_file, min(seconds, 15.0))
            result["cpu_ratio_vs_bare_read"] = stream["host_cpu_percent"] / max(
                peer["host_cpu_percent"], 1e-9)
            with Rig(port_file=port_file) as rig:
                rig.set_rate(rate_hz)
                result["set_pressure_ack_pty"] = pty_rtt = _round_trips(rig, round_trips)
            with Rig(f"socket://127.0.0.1:{tcp_port}") as rig:
                rig.set_rate(rate_hz)
                result["set_pressure_ack_tcp"] = tcp_rtt = _round_trips(rig, round_trips)
            result["rtt_median_ratio_tcp_vs_pty"] = tcp_rtt["median_ms"] / pty_rtt["median_ms"]
            result["zero_lost_frames"] = stream["frames_lost"] == 0
            result["ok"] = True
        except (RuntimeError, OSError) as exc:
            result["ok"] = False
            result["error"] = f"{type(exc).__name__}: {exc}"
        finally:
            stop_simulator(proc)
    return result
