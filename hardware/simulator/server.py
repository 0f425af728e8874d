"""Serve the simulated device in real time over a pseudo-terminal and/or TCP on 127.0.0.1.

One thread, one ``select`` loop: read host bytes into the simulated UART, step the firmware
(on the monotonic clock, so 1 kHz sampling is real), pass every device frame through the
seeded link faults and write it to the connected endpoints. Scheduled faults (stall,
disconnect, sensor failure, stuck valve) fire at their times since start.

Each endpoint (the pty, each TCP client) is its own host source for the firmware, which
lets only one of them control the device. Every device frame goes to every connected
endpoint, in order, so each host sees one contiguous sequence (its gap detection holds);
a host tells its own replies by the seq it sent (PROTOCOL.md section 2).

The pseudo-terminal is reached through a stable symlink (its path is what the port file
holds), because a disconnect closes the pty and a new one gets a new ``/dev/pts/N``. While
no host has the pty open the device's output is discarded (a UART nobody listens to); a
host should flush its input after opening (PROTOCOL.md section 1).
"""

from __future__ import annotations

import contextlib
import errno
import fcntl
import json
import os
import select
import socket
import tempfile
import threading
import time
import tty
from collections import deque
from pathlib import Path

from hardware.firmware.config import FirmwareConfig
from hardware.firmware.device import Firmware
from hardware.simulator.clock import MonotonicClock
from hardware.simulator.faults import FaultLog, FaultPlan, LinkFaults, frame_seq
from hardware.simulator.sim_hal import SimHal

#: Device output held per endpoint before the oldest frames are dropped (logged "overflow").
MAX_PENDING_BYTES = 1 << 20
#: After a disconnect starts, the endpoint stays open this long so the host drains it.
DISCONNECT_DRAIN_S = 0.05
#: Once a host opens the pty, output is held (queued) this long before it is written, so a
#: host that flushes its input right after opening (pyserial reset_input_buffer) loses
#: nothing.
HOST_GRACE_S = 0.05


class _Endpoint:
    """One byte pipe to a host with its own queue of whole frames still to write."""

    name = "endpoint"
    source = 0  # the firmware's id of this host

    def __init__(self, log: FaultLog) -> None:
        self.log = log
        self.pending: deque[bytes] = deque()  # frames to write, in order
        self.pending_bytes = 0
        self.current: bytes | None = None  # the frame being written (always goes out whole)
        self.offset = 0  # bytes of `current` already written

    @property
    def connected(self) -> bool:
        raise NotImplementedError

    def fileno_read(self) -> int | None:
        raise NotImplementedError

    def queue(self, frame: bytes, t_s: float) -> None:
        if not self.connected:
            return
        self.pending.append(frame)
        self.pending_bytes += len(frame)
        while self.pending_bytes > MAX_PENDING_BYTES and len(self.pending) > 1:
            old = self.pending.popleft()
            self.pending_bytes -= len(old)
            self.log.log("overflow", t_s, endpoint=self.name, seq=frame_seq(old))

    @property
    def has_output(self) -> bool:
        return bool(self.current or self.pending)

    def clear(self) -> None:
        self.pending.clear()
        self.pending_bytes = 0
        self.current = None
        self.offset = 0

    @property
    def writable(self) -> bool:
        return self.connected

    def flush(self) -> None:
        while self.writable:
            if self.current is None:
                if not self.pending:
                    return
                self.current = self.pending.popleft()
                self.pending_bytes -= len(self.current)
                self.offset = 0
            head = self.current
            try:
                n = self._write(head[self.offset :] if self.offset else head)
            except BlockingIOError:
                return
            except OSError:
                self._lost()
                return
            self.offset += n
            if self.offset < len(head):
                return
            self.current = None
            self.offset = 0

    def _write(self, data: bytes) -> int:
        raise NotImplementedError

    def _lost(self) -> None:
        self.clear()


class PtyEndpoint(_Endpoint):
    """A pseudo-terminal in raw mode behind a symlink that survives reopening."""

    name = "pty"
    source = 1

    def __init__(self, log: FaultLog, link_path: Path) -> None:
        super().__init__(log)
        self.link_path = link_path
        self.master: int | None = None
        self.slave_path: str | None = None
        self.host_present = False
        self._present_since = 0.0

    def open(self) -> None:
        master, slave = os.openpty()
        tty.setraw(slave)
        self.slave_path = os.ttyname(slave)
        # Do not keep the slave open: then reading the master fails with EIO while no host
        # has the port open, which is how the device knows nobody listens.
        os.close(slave)
        flags = fcntl.fcntl(master, fcntl.F_GETFL)
        fcntl.fcntl(master, fcntl.F_SETFL, flags | os.O_NONBLOCK)
        self.master = master
        self.host_present = False
        tmp = self.link_path.with_name(self.link_path.name + ".new")
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()
        os.symlink(self.slave_path, tmp)
        os.replace(tmp, self.link_path)

    def close(self) -> None:
        # Remove the symlink first: its /dev/pts/N number may be reused by another process's
        # pty, which a reconnecting host must not open by mistake.
        with contextlib.suppress(FileNotFoundError):
            self.link_path.unlink()
        if self.master is not None:
            os.close(self.master)
        self.master = None
        self.host_present = False
        self.clear()

    @property
    def connected(self) -> bool:
        return self.master is not None and self.host_present

    @property
    def writable(self) -> bool:
        # Output is held (queued, not lost) for HOST_GRACE_S after a host opened the pty.
        return self.connected and time.monotonic() - self._present_since >= HOST_GRACE_S

    def fileno_read(self) -> int | None:
        return self.master if self.master is not None and self.host_present else None

    def _present(self) -> None:
        if not self.host_present:
            self._present_since = time.monotonic()
        self.host_present = True

    def read(self) -> bytes:
        """Host bytes (maybe empty); also notices a host opening or closing the port."""
        if self.master is None:
            return b""
        try:
            data = os.read(self.master, 65536)
        except BlockingIOError:
            self._present()
            return b""
        except OSError as exc:
            if exc.errno != errno.EIO:
                raise
            if self.host_present:
                self.clear()
            self.host_present = False
            return b""
        self._present()
        return data

    def _write(self, data: bytes) -> int:
        return os.write(self.master, data)


class TcpEndpoint(_Endpoint):
    """A listening socket on 127.0.0.1 with at most one client (a second one is refused)."""

    name = "tcp"

    def __init__(self, log: FaultLog, port: int) -> None:
        super().__init__(log)
        self.server = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        self.server.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        self.server.bind(("127.0.0.1", port))
        self.server.listen(4)
        self.server.setblocking(False)
        self.port = self.server.getsockname()[1]
        self.client: socket.socket | None = None
        self.accepting = True
        self.source = 1  # a new id per client (2, 3, ...), so a new host is not the old one

    @property
    def url(self) -> str:
        return f"socket://127.0.0.1:{self.port}"

    @property
    def connected(self) -> bool:
        return self.client is not None

    def fileno_read(self) -> int | None:
        return self.client.fileno() if self.client is not None else None

    def accept(self) -> None:
        if not self.accepting:
            return
        try:
            conn, _ = self.server.accept()
        except BlockingIOError:
            return
        if self.client is not None:
            conn.close()
            return
        conn.setblocking(False)
        conn.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        self.client = conn
        self.source += 1

    def read(self) -> bytes:
        if self.client is None:
            return b""
        try:
            data = self.client.recv(65536)
        except BlockingIOError:
            return b""
        except OSError:
            data = b""
        if not data:
            self.drop_client()
        return data

    def drop_client(self) -> None:
        if self.client is not None:
            self.client.close()
        self.client = None
        self.clear()

    def _write(self, data: bytes) -> int:
        return self.client.send(data)

    def _lost(self) -> None:
        self.drop_client()

    def close(self) -> None:
        self.drop_client()
        self.server.close()


class SimulatorServer:
    """The firmware on a simulated rig, served until :meth:`stop` (or ``duration_s``)."""

    def __init__(
        self,
        response,
        config: FirmwareConfig | None = None,
        plan: FaultPlan | None = None,
        seed: int = 0,
        port_file: str | Path | None = None,
        tcp_port: int | None = None,
        log_stream=None,
    ) -> None:
        if port_file is None and tcp_port is None:
            raise ValueError("port_file = tcp_port = None is not allowed: nowhere to serve")
        self.log = FaultLog(log_stream)
        self.plan = plan if plan is not None else FaultPlan()
        self.clock = MonotonicClock()
        self.hal = SimHal(self.clock, response, seed=seed)
        self.firmware = Firmware(self.hal, config)
        self.link = LinkFaults(self.plan, self.log, seed)
        self.hal.tx_sink = self._on_device_frame
        self._stop = threading.Event()
        self._stalled_until: float | None = None
        self._down_until: float | None = None
        self._down_seqs: list[int] = []
        self._close_at: float | None = None
        self._awaiting_host_since: float | None = None
        self._schedule = self.plan.timed_events()
        self._watchdog_vent = None  # the firmware's last watchdog vent already logged
        self.endpoints: list = []
        self._present_sources: set[int] = set()
        self._tmpdir = None
        self.port_file = Path(port_file) if port_file is not None else None
        self.pty: PtyEndpoint | None = None
        self.tcp: TcpEndpoint | None = None
        try:
            if tcp_port is not None:
                self.tcp = TcpEndpoint(self.log, tcp_port)
                self.endpoints.append(self.tcp)
            if self.port_file is not None:
                self._tmpdir = tempfile.mkdtemp(prefix="pasoro-sim-")
                self.pty = PtyEndpoint(self.log, Path(self._tmpdir) / "tty")
                self.pty.open()
                self.endpoints.append(self.pty)
                self._write_port_file()
        except BaseException:
            self.close(remove_port_file=False)  # no stray pty, temporary directory or socket
            raise
        self.started = threading.Event()
        self._status(
            "serving",
            port=str(self.pty.link_path) if self.pty else None,
            pts=self.pty.slave_path if self.pty else None,
            url=self.tcp.url if self.tcp else None,
        )

    def _write_port_file(self) -> None:
        """Atomically (a reader never sees half a path); the temporary file never stays."""
        tmp = self.port_file.with_name(self.port_file.name + ".tmp")
        try:
            tmp.write_text(str(self.pty.link_path) + "\n")
            os.replace(tmp, self.port_file)
        except BaseException:
            with contextlib.suppress(OSError):
                tmp.unlink()
            raise

    @property
    def port_path(self) -> str | None:
        return str(self.pty.link_path) if self.pty else None

    def _status(self, event: str, **fields) -> None:
        if self.log.stream is not False:
            print(json.dumps({"event": event, **fields}), file=self.log.stream, flush=True)

    def _now_s(self) -> float:
        return self.clock.now_us() / 1e6

    # --- device output --------------------------------------------------------------------
    def _on_device_frame(self, frame: bytes, to: int | None = None) -> None:
        del to  # every host sees every frame (see the module docstring)
        t_s = self._now_s()
        if self._awaiting_host_since is not None and self._host_back():
            self._log_disconnect(t_s)
        if self._down_until is not None or self._awaiting_host_since is not None:
            # Lost to the disconnect: until a host is back on the reopened link.
            self._down_seqs.append(frame_seq(frame))
            return
        wire_frame = self.link.apply(frame, t_s)
        if wire_frame is None:
            return
        for endpoint in self.endpoints:
            endpoint.queue(wire_frame, t_s)

    # --- scheduled faults -----------------------------------------------------------------
    def _fire_due(self, t_s: float) -> None:
        if self._stalled_until is not None and t_s >= self._stalled_until:
            held = sum(len(e.pending) for e in self.endpoints)
            self._status("stall_end", t_s=round(t_s, 6), held_frames=held)
            self._stalled_until = None
        if self._close_at is not None and t_s >= self._close_at:
            self._close_for_disconnect()
        if self._down_until is not None and t_s >= self._down_until:
            self._reconnect(t_s)
        while self._schedule and self._schedule[0][0] <= t_s:
            at_s, kind, arg = self._schedule.pop(0)
            if kind == "stall":
                self._stalled_until = t_s + float(arg)
                self.log.log("stall", t_s, at_s=at_s, duration_s=arg)
            elif kind == "disconnect":
                self._disconnect(t_s, at_s, float(arg))
            elif kind == "sensor":
                self.hal.fail_sensor(str(arg))
                self.log.log("sensor", t_s, at_s=at_s, sensor=arg)
            elif kind == "stuck":
                self.hal.stick_valve(int(arg))
                self.log.log("stuck", t_s, at_s=at_s, channel=arg)

    def _disconnect(self, t_s: float, at_s: float, down_s: float) -> None:
        """Cut the link: from now on device frames are lost (and logged); after a short
        drain (so the host reads what was already written) the pty/socket is closed."""
        self._down_until = t_s + down_s
        self._down_at = (at_s, down_s)
        self._close_at = t_s + DISCONNECT_DRAIN_S
        self._down_seqs = []
        for k, endpoint in enumerate(self.endpoints):
            # Frames queued but not yet written are cut off too (a partly written frame
            # still goes out whole): they count as lost.
            cut = list(endpoint.pending)
            endpoint.pending.clear()
            endpoint.pending_bytes = 0
            if k == len(self.endpoints) - 1:
                self._down_seqs.extend(frame_seq(f) for f in cut)
        if self.tcp is not None:
            self.tcp.accepting = False

    def _close_for_disconnect(self) -> None:
        self._close_at = None
        if self.pty is not None:
            self.pty.close()
        if self.tcp is not None:
            self.tcp.drop_client()

    def _reconnect(self, t_s: float) -> None:
        """Reopen the pty / accept again; the loss is logged once a host is back."""
        self._down_until = None
        if self.pty is not None:
            self.pty.open()
        if self.tcp is not None:
            self.tcp.accepting = True
        self._awaiting_host_since = t_s
        self._status("reconnected", port=self.port_path,
                     pts=self.pty.slave_path if self.pty else None)

    def _host_back(self) -> bool:
        """After a disconnect: has a host opened the link again?"""
        return any(e.connected for e in self.endpoints)

    def _log_disconnect(self, t_s: float) -> None:
        at_s, down_s = self._down_at
        lost = sorted({s for s in self._down_seqs if s is not None})
        self.log.log("disconnect", t_s, at_s=at_s, down_s=down_s, lost_frames=len(lost),
                     lost_seqs=lost)
        self._awaiting_host_since = None
        self._down_seqs = []

    # --- loop -----------------------------------------------------------------------------
    def stop(self) -> None:
        self._stop.set()

    def serve(self, duration_s: float | None = None) -> dict:
        """Run until :meth:`stop`, KeyboardInterrupt or ``duration_s`` of serving (counted
        from this call, not from start-up: on a loaded machine the set-up can take longer
        than a short duration); returns the summary."""
        self.started.set()
        end_s = None if duration_s is None else self._now_s() + duration_s
        try:
            while not self._stop.is_set():
                t_s = self._now_s()
                self._fire_due(t_s)
                stalled = self._stalled_until is not None
                if not stalled:
                    self._pump_input()
                self.firmware.step()
                self._release_gone_hosts()
                self._log_watchdog_vent()
                if not stalled:
                    for endpoint in self.endpoints:
                        endpoint.flush()
                if end_s is not None and t_s >= end_s:
                    break  # after this step: a loop woken late has sent the slots it owed
                self._wait(stalled)
        except KeyboardInterrupt:
            pass
        finally:
            self.close()
        return self.summary()

    def _log_watchdog_vent(self) -> None:
        """A status line per watchdog vent: its FAULT frame may be lost (a disconnect), so
        the simulator's log is where a test reads when the device vented."""
        vent = self.firmware.watchdog_vent
        if vent is not None and vent is not self._watchdog_vent:
            self._watchdog_vent = vent
            self._status("watchdog_vent", t_s=round(vent[0] / 1e6, 6),
                         since_host_ms=round(vent[1], 3))

    def _pump_input(self) -> None:
        for endpoint in self.endpoints:
            if isinstance(endpoint, TcpEndpoint):
                endpoint.accept()
            data = endpoint.read()
            if data:
                self.hal.feed(endpoint.source, data)

    def _release_gone_hosts(self) -> None:
        """A host whose port closed (or was cut) controls nothing any more."""
        present = {e.source for e in self.endpoints if e.connected}
        for source in self._present_sources - present:
            self.firmware.release(source)
        self._present_sources = present

    def _wait(self, stalled: bool) -> None:
        timeout = self.firmware.time_to_next_event_us() / 1e6
        if self._schedule:
            timeout = min(timeout, max(0.0, self._schedule[0][0] - self._now_s()))
        timeout = min(timeout, 0.002)  # poll the pty for a host at least every 2 ms
        if timeout <= 0:
            return
        readers, writers = [], []
        if not stalled:
            for endpoint in self.endpoints:
                fd = endpoint.fileno_read()
                if fd is not None:
                    readers.append(fd)
                    if endpoint.has_output and endpoint.writable:
                        writers.append(fd)
            if self.tcp is not None and self.tcp.accepting:
                readers.append(self.tcp.server.fileno())
        with contextlib.suppress(OSError, ValueError):
            select.select(readers, writers, [], timeout)

    def close(self, remove_port_file: bool = True) -> None:
        if self._awaiting_host_since is not None or self._down_until is not None:
            self._log_disconnect(self._now_s())  # the host never came back
        for endpoint in self.endpoints:
            with contextlib.suppress(OSError):
                endpoint.close()
        if self.port_file is not None and remove_port_file:
            with contextlib.suppress(FileNotFoundError):
                self.port_file.unlink()
        if self._tmpdir is not None:
            with contextlib.suppress(OSError):
                for p in Path(self._tmpdir).iterdir():
                    p.unlink()
                os.rmdir(self._tmpdir)
            self._tmpdir = None

    def summary(self) -> dict:
        fw = self.firmware
        return {
            "uptime_s": round(self._now_s(), 3),
            "frames_sent": fw.tx_frames,
            "host_frames_received": fw.rx_frames,
            "host_frame_errors": fw.decoder_errors,
            "control_overruns": fw.control_overruns,
            "sample_overruns": fw.sample_overruns,
            "faults_injected": dict(self.log.counts),
            "lost_frames_injected": len(self.log.lost_seqs()),
            "port": self.port_path,
            "url": self.tcp.url if self.tcp else None,
        }
