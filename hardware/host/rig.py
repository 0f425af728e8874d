"""``Rig``: the host end of the serial link to the rig firmware (PROTOCOL.md).

Threads: a reader (bytes -> ``FrameDecoder`` -> messages, gap detection, ACK matching,
callbacks) and a heartbeat sender (every ``heartbeat_s``, default 0.1 s, a fifth of the
device's 500 ms watchdog). Writes are serialised by a lock. When the link drops (pyserial
raises, or the pty/socket closes) the reader reconnects with bounded retries and
exponential back-off, repeats the handshake, re-applies the last set-point if asked to,
and reports ``disconnect``/``reconnect`` events; frames lost meanwhile show up as a gap
because the device keeps counting.

The valves are vented on every way out: ``close()`` (and so the context manager's exit,
also on an exception), and :func:`hardware.host.safety.vent_on_signals` for SIGINT, SIGTERM
and interpreter exit.
"""

from __future__ import annotations

import contextlib
import math
import socket
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from hardware.host.errors import CommandRefusedError, LinkLostError, ProtocolVersionError
from hardware.host.limits import check_setpoints
from hardware.host.sequence import SequenceTracker
from hardware.protocol import wire
from hardware.protocol.framing import FrameDecoder
from hardware.protocol.messages import (
    Ack,
    Fault,
    Header,
    Heartbeat,
    Hello,
    Info,
    Message,
    Nak,
    ProtocolError,
    ResetFault,
    Sample,
    SetPressure,
    SetRate,
    Vent,
    decode_frame,
    encode,
)
from hardware.recorder.rows import EventRow

NAK_NAMES = {
    wire.NAK_BAD_VERSION: "BAD_VERSION",
    wire.NAK_UNKNOWN_TYPE: "UNKNOWN_TYPE",
    wire.NAK_BAD_LENGTH: "BAD_LENGTH",
    wire.NAK_BAD_VALUE: "BAD_VALUE",
    wire.NAK_FAULT_LATCHED: "FAULT_LATCHED",
    wire.NAK_FAULT_PERSISTS: "FAULT_PERSISTS",
}
FAULT_NAMES = {
    wire.FAULT_CLEARED: "CLEARED",
    wire.FAULT_OVER_PRESSURE: "OVER_PRESSURE",
    wire.FAULT_HEARTBEAT_LOST: "HEARTBEAT_LOST",
    wire.FAULT_SENSOR_FAILED: "SENSOR_FAILED",
}

MAX_BACKOFF_S = 0.1

SampleCallback = Callable[[float, Header, Sample], None]
EventCallback = Callable[[EventRow], None]


@dataclass(frozen=True)
class RigInfo:
    """What the device said in INFO, plus the host's effective limit (kPa)."""

    firmware_version: str
    protocol_version: int
    device_max_kpa: float
    host_max_kpa: float
    sample_rate_hz: int
    max_sample_rate_hz: int
    heartbeat_timeout_ms: int
    slew_kpa_per_s: float

    def as_dict(self) -> dict:
        return dict(self.__dict__)


class _Pending:
    __slots__ = ("event", "reply", "t_us")

    def __init__(self) -> None:
        self.event = threading.Event()
        self.reply: Message | None = None
        self.t_us = 0  # device clock when it answered


class Rig:
    """Connection to the rig. Use as a context manager; it vents and closes on exit.

    Args:
        url: a pyserial URL: device path, pseudo-terminal path, ``socket://127.0.0.1:PORT``,
            ``loop://``.
        max_kpa: host-side limit for set-points (kPa); ``None`` = the device's ``max_kpa``.
            Above the device's limit is refused at :meth:`connect`.
        port_file: a file holding the port path (``pasoro rig simulate --port-file``); re-read
            on reconnect, since a re-created pseudo-terminal gets a new path.
        on_sample / on_event: callbacks run on the reader thread (keep them short).
        command_timeout_s / link_timeout_s: wait per try for an ACK, and how long a command
            keeps retrying through a stalled or reconnecting link before it fails.
        reconnect_attempts / reconnect_backoff_s: bounded retries, back-off doubling from
            ``reconnect_backoff_s`` up to ``MAX_BACKOFF_S`` (0.1 s: a late reconnect loses
            the frames the device sends meanwhile, so retry often but not forever).
        restore_setpoint: after a reconnect re-send the last set-point (the device vents
            when the link is lost); False leaves the channels vented.
    """

    def __init__(
        self,
        url: str | None = None,
        *,
        max_kpa: float | None = None,
        port_file: str | Path | None = None,
        baudrate: int = 1_000_000,
        heartbeat_s: float = 0.1,
        command_timeout_s: float = 0.25,
        link_timeout_s: float = 5.0,
        reconnect_attempts: int = 50,
        reconnect_backoff_s: float = 0.02,
        restore_setpoint: bool = True,
        on_sample: SampleCallback | None = None,
        on_event: EventCallback | None = None,
    ) -> None:
        if url is None and port_file is None:
            raise ValueError("--port = None is not allowed: give a pyserial URL or a port file")
        if max_kpa is not None and not (math.isfinite(max_kpa) and max_kpa > 0):
            raise ValueError(f"--max-kpa = {max_kpa} is not allowed: need > 0 kPa")
        if not 0.01 <= heartbeat_s <= 0.25:
            raise ValueError(
                f"heartbeat_s = {heartbeat_s} is not allowed: 0.01 to 0.25 s (watchdog 0.5 s)"
            )
        if reconnect_attempts < 0:
            raise ValueError(f"reconnect_attempts = {reconnect_attempts} is not allowed: >= 0")
        self.url = url
        self.port_file = None if port_file is None else Path(port_file)
        self.requested_max_kpa = max_kpa
        self.baudrate = baudrate
        self.heartbeat_s = heartbeat_s
        self.command_timeout_s = command_timeout_s
        self.link_timeout_s = link_timeout_s
        self.reconnect_attempts = reconnect_attempts
        self.reconnect_backoff_s = reconnect_backoff_s
        self.restore_setpoint = restore_setpoint
        self.on_sample = on_sample
        self.on_event = on_event

        self.info: RigInfo | None = None
        self.sequence = SequenceTracker()
        self.decoder = FrameDecoder()
        self.last_sample: Sample | None = None
        self.last_targets_kpa: tuple[float, float, float] = (0.0, 0.0, 0.0)
        self.naks = 0
        self.faults: list[Fault] = []
        self.disconnects = 0
        self.reconnects = 0
        self.bad_messages = 0
        self.link_generation = 0  # +1 per (re)connect or device vent; lets callers notice
        self.last_ack_t_us = 0  # device clock (u32 us) of the last ACK: when a command took effect

        self._port = None
        self._tx_lock = threading.Lock()
        self._setpoint_lock = threading.Lock()
        self._tx_seq = 0
        self._pending: dict[int, _Pending] = {}
        self._info_event = threading.Event()
        self._info_msg: Info | None = None
        self._foreign_version: int | None = None
        self._stop = threading.Event()
        self._link_up = threading.Event()
        self._link_failed: str | None = None
        self._heartbeat_paused = threading.Event()
        self._reader: threading.Thread | None = None
        self._heartbeat: threading.Thread | None = None
        self._closed = False
        self._vented_on_close = False

    # -- public API ---------------------------------------------------------------------------
    @property
    def connected(self) -> bool:
        return self._link_up.is_set()

    @property
    def link_failed(self) -> str | None:
        """Why the link is gone for good (reconnect attempts used up), else None."""
        return self._link_failed

    @property
    def max_kpa(self) -> float:
        if self.info is None:
            raise LinkLostError("not connected: call connect() first")
        return self.info.host_max_kpa

    def connect(self, timeout_s: float = 2.0) -> RigInfo:
        """Open the port, handshake (protocol version check) and start the threads."""
        if self._closed or self._stop.is_set():
            raise LinkLostError("this Rig was closed or failed to connect: make a new one")
        self._open_port()
        try:
            info = self._handshake(timeout_s)
        except BaseException:
            self._stop.set()  # ends the reader thread started by _open_port
            self._close_port()
            raise
        self._link_up.set()
        self.link_generation += 1
        self._heartbeat = threading.Thread(target=self._heartbeat_loop, name="rig-heartbeat",
                                           daemon=True)
        self._heartbeat.start()
        return info

    def set_pressure(self, targets_kpa, timeout_s: float | None = None) -> Ack:
        """Command channel targets (kPa); refused with ``ValueError`` above ``max_kpa``."""
        targets = check_setpoints(targets_kpa, self.max_kpa)
        with self._setpoint_lock:  # ordered with a concurrent restore (see _restore)
            ack = self.command(SetPressure(targets), timeout_s)
            self.last_targets_kpa = targets
        return ack

    def vent(self, channel_mask: int = 0x07, timeout_s: float | None = None,
             link_timeout_s: float | None = None) -> Ack:
        """Open the vent valves of the channels in ``channel_mask`` (0x07 = all)."""
        if not 1 <= channel_mask <= 0x07:
            raise ValueError(f"channel_mask = {channel_mask} is not allowed: 1 to 7")
        ack = self.command(Vent(channel_mask), timeout_s, link_timeout_s)
        if channel_mask == 0x07:
            with self._setpoint_lock:
                self.last_targets_kpa = (0.0, 0.0, 0.0)
        self._emit("vent", {"channel_mask": channel_mask})
        return ack

    def reset_fault(self) -> Ack:
        return self.command(ResetFault())

    def set_rate(self, rate_hz: int) -> Ack:
        limit = self.info.max_sample_rate_hz if self.info else 1000
        if not 0 <= rate_hz <= limit:
            raise ValueError(f"--rate-hz = {rate_hz} is not allowed: 0 to {limit} Hz")
        return self.command(SetRate(int(rate_hz)))

    def pause_heartbeat(self, paused: bool = True) -> None:
        """Stop (or resume) sending heartbeats; for watchdog tests only."""
        if paused:
            self._heartbeat_paused.set()
        else:
            self._heartbeat_paused.clear()

    def command(self, msg: Message, timeout_s: float | None = None,
                link_timeout_s: float | None = None) -> Ack:
        """Send ``msg`` and wait for its ACK; NAK -> :class:`CommandRefusedError`.

        Without an answer within ``timeout_s`` the command is repeated with a new seq (every
        command is idempotent) until ``link_timeout_s`` has passed, so a stalled link of up
        to that long (or a reconnect) does not fail the run; then :class:`LinkLostError`.
        """
        timeout = self.command_timeout_s if timeout_s is None else timeout_s
        give_up = time.monotonic() + (self.link_timeout_s if link_timeout_s is None
                                      else link_timeout_s)
        tries = 0
        while True:
            self._wait_link(timeout_s=max(0.0, give_up - time.monotonic()))
            pending = _Pending()
            tries += 1
            try:
                seq = self._send(msg, pending)
            except LinkLostError:
                if time.monotonic() >= give_up:
                    raise
                time.sleep(0.01)  # the link dropped between the check and the write
                continue
            if pending.event.wait(timeout):
                reply = pending.reply
                if isinstance(reply, Nak):
                    name = NAK_NAMES.get(reply.reason, str(reply.reason))
                    raise CommandRefusedError(
                        f"device refused {type(msg).__name__} (seq {seq}): NAK {name}",
                        reply.reason,
                    )
                assert isinstance(reply, Ack)
                self.last_ack_t_us = pending.t_us
                return reply
            with self._tx_lock:
                self._pending.pop(seq, None)
            if time.monotonic() >= give_up:
                raise LinkLostError(
                    f"no ACK for {type(msg).__name__} after {tries} tries "
                    f"({timeout} s each)"
                )

    def close(self) -> None:
        """Vent (best effort, also on a broken link), stop the threads, close the port."""
        if self._closed:
            return
        try:
            if self._link_up.is_set():
                with contextlib.suppress(Exception):
                    # retry for 1 s at most: past that the device's watchdog vents anyway
                    self.vent(timeout_s=0.2, link_timeout_s=1.0)
                    self._vented_on_close = True
            if not self._vented_on_close and self._port is not None:
                # no ACK possible: fire the frame anyway, the watchdog vents within 0.5 s
                with contextlib.suppress(Exception):
                    self._send(Vent(0x07), None)
        finally:
            self._closed = True
            self._stop.set()
            for thread in (self._heartbeat, self._reader):
                if thread is not None and thread is not threading.current_thread():
                    thread.join(2.0)
            self._close_port()

    def __enter__(self) -> Rig:
        if self.info is None:
            self.connect()
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def stats(self) -> dict:
        """Counters of the link: frames, losses, decoder errors, NAKs, reconnects."""
        d = self.decoder
        return {
            "frames_received": self.sequence.received,
            "frames_lost": self.sequence.lost,
            "gaps": self.sequence.gaps,
            "decoder_errors": d.errors,
            "crc_errors": d.crc_errors,
            "cobs_errors": d.cobs_errors,
            "bad_messages": self.bad_messages,
            "naks": self.naks,
            "faults": len(self.faults),
            "disconnects": self.disconnects,
            "reconnects": self.reconnects,
        }

    # -- port and handshake -------------------------------------------------------------------
    def _resolve_url(self) -> str:
        if self.port_file is not None:
            try:
                text = self.port_file.read_text().strip()
            except OSError as exc:
                raise LinkLostError(f"--port-file {self.port_file}: {exc}") from exc
            if text:
                return text
        if self.url is None:
            raise LinkLostError(f"--port-file {self.port_file} is empty")
        return self.url

    def _make_port(self):
        """Open the URL with pyserial; small frames go out at once also over TCP."""
        import serial

        url = self._resolve_url()
        try:
            port = serial.serial_for_url(url, baudrate=self.baudrate, timeout=0.02,
                                         write_timeout=1.0)
        except (serial.SerialException, OSError, ValueError) as exc:
            raise LinkLostError(f"cannot open {url}: {exc}") from exc
        sock = getattr(port, "_socket", None)  # pyserial's socket:// handler keeps it here
        if sock is not None:
            # without TCP_NODELAY, Nagle holds a command while the previous one is unacked
            with contextlib.suppress(OSError):
                sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        return port

    def _open_port(self) -> None:
        port = self._make_port()
        with contextlib.suppress(Exception):
            port.reset_input_buffer()  # the device streams whether or not we listen
        self._port = port
        if self._reader is None or not self._reader.is_alive():
            self._reader = threading.Thread(target=self._reader_loop, name="rig-reader",
                                            daemon=True)
            self._reader.start()

    def _close_port(self) -> None:
        port, self._port = self._port, None
        if port is not None:
            with contextlib.suppress(Exception):
                port.close()

    def _handshake(self, timeout_s: float) -> RigInfo:
        self._info_event.clear()
        self._foreign_version = None
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            self._send(Hello(), None)
            if self._info_event.wait(min(0.3, max(0.01, deadline - time.monotonic()))):
                break
            if self._foreign_version is not None:
                break
        info = self._info_msg
        if self._foreign_version is not None and (info is None or not self._info_event.is_set()):
            raise ProtocolVersionError(
                f"device speaks protocol version {self._foreign_version}, this host speaks "
                f"version {wire.PROTOCOL_VERSION}: update the firmware or pasoro"
            )
        if info is None or not self._info_event.is_set():
            raise LinkLostError(
                f"no INFO from {self._resolve_url()} within {timeout_s} s (HELLO sent)"
            )
        if info.protocol_version != wire.PROTOCOL_VERSION:
            raise ProtocolVersionError(
                f"device reports protocol version {info.protocol_version} in INFO, this host "
                f"speaks version {wire.PROTOCOL_VERSION}: update the firmware or pasoro"
            )
        host_max = info.max_kpa if self.requested_max_kpa is None else self.requested_max_kpa
        if host_max > info.max_kpa:
            raise ValueError(
                f"--max-kpa = {host_max:g} is not allowed: above the device's limit "
                f"{info.max_kpa:g} kPa"
            )
        self.info = RigInfo(
            info.firmware_version,
            info.protocol_version,
            float(info.max_kpa),
            float(host_max),
            int(info.sample_rate_hz),
            int(info.max_sample_rate_hz),
            int(info.heartbeat_timeout_ms),
            float(info.slew_kpa_per_s),
        )
        return self.info

    def _send(self, msg: Message, pending: _Pending | None) -> int:
        port = self._port
        if port is None:
            raise LinkLostError("port is closed")
        with self._tx_lock:
            seq = self._tx_seq
            self._tx_seq = (seq + 1) & 0xFFFF
            if pending is not None:
                self._pending[seq] = pending
            data = encode(msg, seq, time.monotonic_ns() // 1000)
            try:
                port.write(data)
            except Exception as exc:
                self._pending.pop(seq, None)
                raise LinkLostError(f"write failed: {exc}") from exc
        return seq

    def _wait_link(self, timeout_s: float) -> None:
        if self._closed:
            raise LinkLostError("rig is closed")
        deadline = time.monotonic() + timeout_s
        # in slices, so a link given up by the reader fails the command at once
        while not self._link_up.wait(min(0.05, max(0.0, deadline - time.monotonic()))):
            if self._link_failed is not None:
                raise LinkLostError(self._link_failed)
            if time.monotonic() >= deadline:
                raise LinkLostError(f"link down for more than {timeout_s} s")

    # -- threads ------------------------------------------------------------------------------
    def _heartbeat_loop(self) -> None:
        next_t = time.monotonic()
        while not self._stop.is_set():
            next_t += self.heartbeat_s
            if self._link_up.is_set() and not self._heartbeat_paused.is_set():
                with contextlib.suppress(LinkLostError):
                    self._send(Heartbeat(), None)
            self._stop.wait(max(0.0, next_t - time.monotonic()))

    def _reader_loop(self) -> None:
        import serial

        while not self._stop.is_set():
            port = self._port
            if port is None:
                time.sleep(0.005)
                continue
            try:
                data = port.read(max(1, port.in_waiting))
            except (serial.SerialException, OSError, TypeError, AttributeError) as exc:
                if self._stop.is_set():
                    return
                self._on_link_lost(str(exc))
                continue
            if data:
                self._on_bytes(data, time.time())

    def _on_bytes(self, data: bytes, host_time: float) -> None:
        from hardware.protocol.messages import VersionMismatchError

        for frame in self.decoder.feed(data):
            try:
                msg = decode_frame(frame)
            except VersionMismatchError as exc:
                self._foreign_version = exc.version
                continue
            except ProtocolError:
                self.bad_messages += 1
                continue
            header = Header(frame.version, frame.msg_type, frame.seq, frame.t_us)
            lost, first = self.sequence.update(frame.seq)
            if lost:
                self._emit("gap", {"lost": lost, "before_type": wire.NAMES.get(frame.msg_type)},
                           seq_from=first, seq_to=first + lost - 1, host_time=host_time)
            self._dispatch(host_time, header, msg)

    def _dispatch(self, host_time: float, header: Header, msg: Message) -> None:
        if isinstance(msg, Sample):
            self.last_sample = msg
            if self.on_sample is not None:
                self.on_sample(host_time, header, msg)
        elif isinstance(msg, Ack | Nak):
            if isinstance(msg, Nak):
                self.naks += 1
                self._emit("nak", {"seq": msg.acked_seq, "type": wire.NAMES.get(msg.acked_type),
                                   "reason": NAK_NAMES.get(msg.reason, msg.reason)},
                           host_time=host_time)
            with self._tx_lock:
                pending = self._pending.pop(msg.acked_seq, None)
            if pending is not None:
                pending.reply = msg
                pending.t_us = header.t_us
                pending.event.set()
        elif isinstance(msg, Info):
            self._info_msg = msg
            self._info_event.set()
        elif isinstance(msg, Fault):
            self.faults.append(msg)
            value = None if math.isnan(msg.value) else msg.value
            self._emit("fault", {"code": msg.code, "name": FAULT_NAMES.get(msg.code, msg.code),
                                 "channel": msg.channel, "value": value, "t_us": header.t_us},
                       host_time=host_time)
            if msg.code == wire.FAULT_HEARTBEAT_LOST or (
                msg.code == wire.FAULT_CLEARED and value == wire.FAULT_HEARTBEAT_LOST
            ):
                self._after_device_vented()

    def _emit(self, kind: str, detail: dict, seq_from: int | None = None,
              seq_to: int | None = None, host_time: float | None = None) -> None:
        if self.on_event is not None:
            self.on_event(EventRow(time.time() if host_time is None else host_time, kind,
                                   detail, seq_from, seq_to))

    def _on_link_lost(self, why: str) -> None:
        """Reader thread: the port failed. Reconnect with bounded retries and back-off."""
        self._link_up.clear()
        self.disconnects += 1
        self._close_port()
        self._emit("disconnect", {"error": why})
        delay = self.reconnect_backoff_s
        for attempt in range(1, self.reconnect_attempts + 1):
            if self._stop.wait(delay):
                return
            delay = min(MAX_BACKOFF_S, delay * 2)
            try:
                self._open_port_for_reconnect()
                self._reconnect_handshake()
            except (LinkLostError, ProtocolVersionError, ValueError) as exc:
                self._close_port()
                why = str(exc)
                continue
            self.reconnects += 1
            self._link_up.set()
            self._emit("reconnect", {"attempt": attempt})
            self._after_device_vented()
            return
        self._link_failed = (
            f"link lost ({why}); {self.reconnect_attempts} reconnect attempts failed"
        )
        self._emit("note", {"link_failed": self._link_failed})

    def _open_port_for_reconnect(self) -> None:
        # no input flush here: frames queued since the drop are data, not stale
        self._port = self._make_port()

    def _reconnect_handshake(self) -> None:
        """HELLO -> INFO on the reader thread itself (it must read the answer too)."""
        self._info_event.clear()
        deadline = time.monotonic() + 1.0
        self._send(Hello(), None)
        next_hello = time.monotonic() + 0.3
        while time.monotonic() < deadline and not self._info_event.is_set():
            try:
                data = self._port.read(max(1, self._port.in_waiting))
            except Exception as exc:
                raise LinkLostError(f"read failed during reconnect: {exc}") from exc
            if data:
                self._on_bytes(data, time.time())
            if time.monotonic() > next_hello and not self._info_event.is_set():
                self._send(Hello(), None)
                next_hello = time.monotonic() + 0.3
        if not self._info_event.is_set():
            raise LinkLostError("no INFO after reconnect")
        if self._info_msg.protocol_version != wire.PROTOCOL_VERSION:
            raise ProtocolVersionError("device protocol version changed across a reconnect")

    def _after_device_vented(self) -> None:
        """The device vented on its own (lost link/heartbeats): tell callers, maybe restore.

        ``link_generation`` changes so the protocol engine repeats the point's dwell.
        """
        self.link_generation += 1
        if self.restore_setpoint and any(self.last_targets_kpa):
            threading.Thread(target=self._restore, daemon=True).start()

    def _restore(self) -> None:
        with self._setpoint_lock, contextlib.suppress(Exception):
            if any(self.last_targets_kpa):
                self.command(SetPressure(self.last_targets_kpa))
                self._emit("note", {"restored_setpoint_kpa": list(self.last_targets_kpa)})
