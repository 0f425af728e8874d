"""Session layer of the host link: handshake, threads, ACK matching, reconnect.

Threads: a **reader** (transport bytes -> ``FrameDecoder`` -> messages; gap detection; ACK,
NAK, INFO and STATUS answered at once), a **delivery** thread that hands SAMPLE frames to
``on_sample`` (the sensor processing and the recorder run there, so a slow sample never
holds an ACK back), and a **heartbeat** sender (every ``heartbeat_s``, a fifth of the
device's 500 ms watchdog). Writes are serialised by a lock. When the link drops, the reader
reopens it with bounded retries and back-off, repeats the handshake, and reports
``disconnect``/``reconnect`` events; frames lost meanwhile show up as a gap because the
device keeps counting.

``link_generation`` counts the times the device may have vented on its own (a reconnect, a
HEARTBEAT_LOST fault, or a CLEARED of one whose HEARTBEAT_LOST never arrived): once per
outage, so a point held across one restarts once.
"""

from __future__ import annotations

import contextlib
import math
import queue
import random
import threading
import time
from collections.abc import Callable
from pathlib import Path

from hardware.host.errors import CommandRefusedError, LinkLostError, PortError, ProtocolVersionError
from hardware.host.sequence import SequenceTracker
from hardware.host.transport import Transport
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
    Sample,
    Status,
    VersionMismatchError,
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
    wire.NAK_NOT_CONTROLLER: "NOT_CONTROLLER",
}
FAULT_NAMES = {
    wire.FAULT_CLEARED: "CLEARED",
    wire.FAULT_OVER_PRESSURE: "OVER_PRESSURE",
    wire.FAULT_HEARTBEAT_LOST: "HEARTBEAT_LOST",
    wire.FAULT_SENSOR_FAILED: "SENSOR_FAILED",
}

MAX_BACKOFF_S = 0.1
#: After a reconnect, a CLEARED(HEARTBEAT_LOST) within this long belongs to the same outage.
RECONNECT_CLEAR_WINDOW_S = 1.0

SampleCallback = Callable[[float, Header, Sample], None]
EventCallback = Callable[[EventRow], None]
_STOP = object()


class Reply:
    """What a command got back: the ACK, its device time and the host seqs of every try."""

    __slots__ = ("ack", "seqs", "t_us")

    def __init__(self, ack: Ack, t_us: int, seqs: list[int]) -> None:
        self.ack, self.t_us, self.seqs = ack, t_us, seqs


class _Pending:
    __slots__ = ("event", "msg_type", "reply", "t_us")

    def __init__(self, msg_type: int = -1) -> None:
        self.msg_type = msg_type
        self.event = threading.Event()
        self.reply: Message | None = None
        self.t_us = 0  # device clock when it answered


class Session:
    """A protocol session over a :class:`Transport` (see the module docstring).

    Args:
        url / port_file: where the device is (see :class:`Transport`).
        heartbeat_s: heartbeat period, 0.01 to 0.25 s (the watchdog is 0.5 s).
        command_timeout_s / link_timeout_s: wait per try for an ACK, and how long a command
            keeps retrying through a stalled or reconnecting link before it fails.
        reconnect_attempts / reconnect_backoff_s: bounded retries, back-off doubling from
            ``reconnect_backoff_s`` up to ``MAX_BACKOFF_S`` (a late reconnect loses the
            frames the device sends meanwhile, so retry often but not forever).
        on_sample / on_event: callbacks (samples on the delivery thread, events on the
            reader thread; keep them short).
    """

    def __init__(
        self,
        url: str | None = None,
        *,
        port_file: str | Path | None = None,
        baudrate: int = 1_000_000,
        heartbeat_s: float = 0.1,
        command_timeout_s: float = 0.25,
        link_timeout_s: float = 5.0,
        reconnect_attempts: int = 50,
        reconnect_backoff_s: float = 0.02,
        on_sample: SampleCallback | None = None,
        on_event: EventCallback | None = None,
    ) -> None:
        if url is None and port_file is None:
            raise ValueError("url = None is not allowed: give a pyserial URL or a port file")
        if not 0.01 <= heartbeat_s <= 0.25:
            raise ValueError(
                f"heartbeat_s = {heartbeat_s} is not allowed: 0.01 to 0.25 s (watchdog 0.5 s)"
            )
        if reconnect_attempts < 0:
            raise ValueError(f"reconnect_attempts = {reconnect_attempts} is not allowed: >= 0")
        self.transport = Transport(url, port_file, baudrate)
        self.url = url
        self.port_file = self.transport.port_file
        self.heartbeat_s = heartbeat_s
        self.command_timeout_s = command_timeout_s
        self.link_timeout_s = link_timeout_s
        self.reconnect_attempts = reconnect_attempts
        self.reconnect_backoff_s = reconnect_backoff_s
        self.on_sample = on_sample
        self.on_event = on_event

        self.device_info: Info | None = None
        self.sequence = SequenceTracker()
        self.decoder = FrameDecoder()
        self.last_sample: Sample | None = None
        self.last_status: Status | None = None
        self.naks = 0
        self.faults: list[Fault] = []
        self.disconnects = 0
        self.reconnects = 0
        self.bad_messages = 0
        self.link_generation = 0  # +1 per (re)connect or device vent; lets callers notice

        self._tx_lock = threading.Lock()
        # A random start: another host on the same device sees our replies too (and we its),
        # and tells them apart by the seq its commands carried.
        self._tx_seq = random.getrandbits(16)
        self._pending: dict[int, _Pending] = {}
        self._info_event = threading.Event()
        self._statuses: dict[int, Status] = {}  # STATUS by the GET_STATUS seq it answers
        self._status_cond = threading.Condition()
        self._foreign_version: int | None = None
        self._stop = threading.Event()
        self._link_up = threading.Event()
        self._link_failed: str | None = None
        self._heartbeat_paused = threading.Event()
        self._samples: queue.SimpleQueue = queue.SimpleQueue()
        self._reader: threading.Thread | None = None
        self._heartbeat: threading.Thread | None = None
        self._delivery: threading.Thread | None = None
        self._closed = False
        self._hb_lost_seen = False  # a HEARTBEAT_LOST arrived and its CLEARED not yet
        self._reconnected_at: float | None = None  # monotonic time of the last reconnect

    # -- state ------------------------------------------------------------------------------
    @property
    def connected(self) -> bool:
        return self._link_up.is_set()

    @property
    def link_failed(self) -> str | None:
        """Why the link is gone for good (reconnect attempts used up), else None."""
        return self._link_failed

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

    # -- open, handshake, close ---------------------------------------------------------------
    def open_session(self, timeout_s: float = 2.0) -> Info:
        """Open the port, HELLO -> INFO (protocol version check), start the threads.

        A port that cannot be opened or does not answer is a :class:`PortError`.
        """
        if self._closed or self._stop.is_set():
            raise LinkLostError("this link was closed or failed to connect: make a new one")
        self.transport.open()
        self._start_threads()
        try:
            info = self._handshake(timeout_s)
        except BaseException:
            self._stop.set()
            self.transport.close()
            raise
        self._link_up.set()
        self.link_generation += 1
        self._heartbeat = threading.Thread(target=self._heartbeat_loop, name="rig-heartbeat",
                                           daemon=True)
        self._heartbeat.start()
        return info

    def _start_threads(self) -> None:
        if self._reader is None or not self._reader.is_alive():
            self._reader = threading.Thread(target=self._reader_loop, name="rig-reader",
                                            daemon=True)
            self._reader.start()
        if self._delivery is None:
            self._delivery = threading.Thread(target=self._delivery_loop, name="rig-samples",
                                              daemon=True)
            self._delivery.start()

    def _handshake(self, timeout_s: float) -> Info:
        self._info_event.clear()
        self._foreign_version = None
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            self._send(Hello(), None)
            if self._info_event.wait(min(0.3, max(0.01, deadline - time.monotonic()))):
                break
            if self._foreign_version is not None:
                break
        info = self.device_info
        if self._foreign_version is not None and (info is None or not self._info_event.is_set()):
            raise ProtocolVersionError(
                f"device speaks protocol version {self._foreign_version}, this host speaks "
                f"version {wire.PROTOCOL_VERSION}: update the firmware or pasoro"
            )
        if info is None or not self._info_event.is_set():
            raise PortError(
                f"no INFO from {self.transport.resolve_url()} within {timeout_s} s (HELLO sent):"
                " not a pasoro rig, or nobody serves it"
            )
        if info.protocol_version != wire.PROTOCOL_VERSION:
            raise ProtocolVersionError(
                f"device reports protocol version {info.protocol_version} in INFO, this host "
                f"speaks version {wire.PROTOCOL_VERSION}: update the firmware or pasoro"
            )
        return info

    def close_session(self) -> None:
        """Stop the threads (delivering the samples already read) and close the port."""
        self._closed = True
        self._stop.set()
        for thread in (self._heartbeat, self._reader):
            if thread is not None and thread is not threading.current_thread():
                thread.join(2.0)
        if self._delivery is not None:
            self._samples.put(_STOP)
            if self._delivery is not threading.current_thread():
                self._delivery.join(5.0)
        self.transport.close()

    def pause_heartbeat(self, paused: bool = True) -> None:
        """Stop (or resume) sending heartbeats; for watchdog tests only."""
        if paused:
            self._heartbeat_paused.set()
        else:
            self._heartbeat_paused.clear()

    # -- commands -----------------------------------------------------------------------------
    def request(self, msg: Message, timeout_s: float | None = None,
                link_timeout_s: float | None = None) -> Reply:
        """Send ``msg`` and wait for its ACK; NAK -> :class:`CommandRefusedError`.

        Without an answer within ``timeout_s`` the command is repeated with a new seq (every
        command is idempotent) until ``link_timeout_s`` has passed, so a stalled link of up
        to that long (or a reconnect) does not fail the run; then :class:`LinkLostError`.
        """
        timeout = self.command_timeout_s if timeout_s is None else timeout_s
        give_up = time.monotonic() + (self.link_timeout_s if link_timeout_s is None
                                      else link_timeout_s)
        seqs: list[int] = []
        while True:
            self._wait_link(timeout_s=max(0.0, give_up - time.monotonic()))
            pending = _Pending(msg.TYPE)
            try:
                seq = self._send(msg, pending)
            except LinkLostError:
                if time.monotonic() >= give_up:
                    raise
                time.sleep(0.01)  # the link dropped between the check and the write
                continue
            seqs.append(seq)
            if pending.event.wait(timeout):
                reply = pending.reply
                if isinstance(reply, Nak):
                    name = NAK_NAMES.get(reply.reason, str(reply.reason))
                    raise CommandRefusedError(
                        f"device refused {type(msg).__name__} (seq {seq}): NAK {name}",
                        reply.reason,
                    )
                assert isinstance(reply, Ack)
                return Reply(reply, pending.t_us, seqs)
            with self._tx_lock:
                self._pending.pop(seq, None)
            if time.monotonic() >= give_up:
                raise LinkLostError(
                    f"no ACK for {type(msg).__name__} after {len(seqs)} tries "
                    f"({timeout} s each)"
                )

    def _send(self, msg: Message, pending: _Pending | None) -> int:
        with self._tx_lock:
            seq = self._tx_seq
            self._tx_seq = (seq + 1) & 0xFFFF
            if pending is not None:
                self._pending[seq] = pending
            try:
                self.transport.write(encode(msg, seq, time.monotonic_ns() // 1000))
            except LinkLostError:
                self._pending.pop(seq, None)
                raise
        return seq

    def _wait_link(self, timeout_s: float) -> None:
        if self._closed:
            raise LinkLostError("the link is closed")
        deadline = time.monotonic() + timeout_s
        # in slices, so a link given up by the reader fails the command at once
        while not self._link_up.wait(min(0.05, max(0.0, deadline - time.monotonic()))):
            if self._link_failed is not None:
                raise LinkLostError(self._link_failed)
            if time.monotonic() >= deadline:
                raise LinkLostError(f"link down for more than {timeout_s} s")

    # -- threads ------------------------------------------------------------------------------
    def wait_status(self, seqs: list[int], timeout_s: float) -> Status | None:
        """The STATUS answering one of our GET_STATUS tries ``seqs``, or None."""
        deadline = time.monotonic() + timeout_s
        with self._status_cond:
            while True:
                for seq in reversed(seqs):
                    if seq in self._statuses:
                        self.last_status = self._statuses.pop(seq)
                        return self.last_status
                left = deadline - time.monotonic()
                if left <= 0:
                    return None
                self._status_cond.wait(left)

    def _heartbeat_loop(self) -> None:
        next_t = time.monotonic()
        while not self._stop.is_set():
            next_t += self.heartbeat_s
            if self._link_up.is_set() and not self._heartbeat_paused.is_set():
                with contextlib.suppress(LinkLostError):
                    self._send(Heartbeat(), None)
            self._stop.wait(max(0.0, next_t - time.monotonic()))

    def _delivery_loop(self) -> None:
        while True:
            item = self._samples.get()
            if item is _STOP:
                return
            callback = self.on_sample
            if callback is not None:
                callback(*item)

    def _reader_loop(self) -> None:
        while not self._stop.is_set():
            if not self.transport.is_open:
                time.sleep(0.005)
                continue
            try:
                data = self.transport.read(0.02)
            except LinkLostError as exc:
                if self._stop.is_set():
                    return
                self._on_link_lost(str(exc))
                continue
            if data:
                self._on_bytes(data, time.time())

    def _on_bytes(self, data: bytes, host_time: float) -> None:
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
            self._samples.put((host_time, header, msg))
        elif isinstance(msg, Ack | Nak):
            with self._tx_lock:
                pending = self._pending.get(msg.acked_seq)
                if pending is None or pending.msg_type != msg.acked_type:
                    return  # another host's reply (or a late one to a try given up)
                del self._pending[msg.acked_seq]
            if isinstance(msg, Nak):
                self.naks += 1
                self._emit("nak", {"seq": msg.acked_seq, "type": wire.NAMES.get(msg.acked_type),
                                   "reason": NAK_NAMES.get(msg.reason, msg.reason)},
                           host_time=host_time)
            pending.reply = msg
            pending.t_us = header.t_us
            pending.event.set()
        elif isinstance(msg, Info):
            self.device_info = msg
            self._info_event.set()
        elif isinstance(msg, Status):
            with self._status_cond:
                self._statuses[msg.request_seq] = msg
                while len(self._statuses) > 64:  # other hosts' answers: keep few
                    del self._statuses[next(iter(self._statuses))]
                self._status_cond.notify_all()
        elif isinstance(msg, Fault):
            self.faults.append(msg)
            value = None if math.isnan(msg.value) else msg.value
            self._emit("fault", {"code": msg.code, "name": FAULT_NAMES.get(msg.code, msg.code),
                                 "channel": msg.channel, "value": value, "t_us": header.t_us},
                       host_time=host_time)
            self._on_fault(msg, value)

    def _on_fault(self, msg: Fault, value: float | None) -> None:
        """Link faults: the device vented on lost heartbeats; count the outage once."""
        if msg.code == wire.FAULT_HEARTBEAT_LOST:
            if not self._hb_lost_seen:
                self._hb_lost_seen = True
                if not self._recently_reconnected():
                    self._device_vented()
        elif msg.code == wire.FAULT_CLEARED and value == wire.FAULT_HEARTBEAT_LOST:
            seen, self._hb_lost_seen = self._hb_lost_seen, False
            if not seen and not self._recently_reconnected():
                self._device_vented()  # its HEARTBEAT_LOST frame was lost
            self._reconnected_at = None

    def _recently_reconnected(self) -> bool:
        t = self._reconnected_at
        return t is not None and time.monotonic() - t < RECONNECT_CLEAR_WINDOW_S

    def _device_vented(self) -> None:
        """The device vented on its own: callers see a new generation (hook for subclasses)."""
        self.link_generation += 1

    def _emit(self, kind: str, detail: dict, seq_from: int | None = None,
              seq_to: int | None = None, host_time: float | None = None) -> None:
        if self.on_event is not None:
            self.on_event(EventRow(time.time() if host_time is None else host_time, kind,
                                   detail, seq_from, seq_to))

    def _on_link_lost(self, why: str) -> None:
        """Reader thread: the port failed. Reconnect with bounded retries and back-off."""
        self._link_up.clear()
        self.disconnects += 1
        self.transport.close()
        self._emit("disconnect", {"error": why})
        delay = self.reconnect_backoff_s
        for attempt in range(1, self.reconnect_attempts + 1):
            if self._stop.wait(delay):
                return
            delay = min(MAX_BACKOFF_S, delay * 2)
            # the device answers our HELLO with CLEARED(HEARTBEAT_LOST) before INFO: it
            # belongs to this outage, which the reconnect below counts once
            self._reconnected_at = time.monotonic()
            try:
                # no input flush here: frames queued since the drop are data, not stale
                self.transport.open(flush_input=False)
                self._reconnect_handshake()
            except (LinkLostError, ProtocolVersionError, ValueError) as exc:
                self.transport.close()
                why = str(exc)
                continue
            self.reconnects += 1
            self._link_up.set()
            self._emit("reconnect", {"attempt": attempt})
            self._reconnected_at = time.monotonic()
            self._hb_lost_seen = False
            self._device_vented()
            return
        self._link_failed = (
            f"link lost ({why}); {self.reconnect_attempts} reconnect attempts failed"
        )
        self._emit("note", {"link_failed": self._link_failed})

    def _reconnect_handshake(self) -> None:
        """HELLO -> INFO on the reader thread itself (it must read the answer too)."""
        self._info_event.clear()
        deadline = time.monotonic() + 1.0
        self._send(Hello(), None)
        next_hello = time.monotonic() + 0.3
        while time.monotonic() < deadline and not self._info_event.is_set():
            data = self.transport.read(0.02)
            if data:
                self._on_bytes(data, time.time())
            if time.monotonic() > next_hello and not self._info_event.is_set():
                self._send(Hello(), None)
                next_hello = time.monotonic() + 0.3
        if not self._info_event.is_set():
            raise LinkLostError("no INFO after reconnect")
        if self.device_info.protocol_version != wire.PROTOCOL_VERSION:
            raise ProtocolVersionError("device protocol version changed across a reconnect")
