"""Device layer of the host link: the rig's typed commands and the host's safety limit.

``Rig`` adds to the :class:`~hardware.host.session.Session` what is specific to this device:
set-points checked against the host limit (never above the device's INFO limit), the time a
set-point really took effect on the device (``last_applied_t_us``, from the ACK or, when the
ACK of an earlier try was lost, from STATUS), vent, rate, RESET_FAULT, STATUS, the latched
fault as the device reported it, and the set-point restored after the device vented on its own.

The valves are vented on every way out: ``close()`` (and so the context manager's exit, also
on an exception), and :func:`hardware.host.safety.vent_on_signals` for SIGINT, SIGTERM and
interpreter exit.
"""

from __future__ import annotations

import contextlib
import math
import threading
from dataclasses import dataclass
from pathlib import Path

from hardware import limits
from hardware.host.errors import CommandRefusedError, LinkLostError
from hardware.host.limits import check_setpoints
from hardware.host.session import FAULT_NAMES, Session
from hardware.protocol import wire
from hardware.protocol.messages import (
    Ack,
    Fault,
    GetStatus,
    Message,
    ResetFault,
    SetPressure,
    SetRate,
    Status,
    Vent,
)

#: Faults that latch (the device vents and refuses set-points until RESET_FAULT).
_LATCHING = (wire.FAULT_OVER_PRESSURE, wire.FAULT_SENSOR_FAILED)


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


@dataclass(frozen=True)
class Latch:
    """A latched fault as the device reported it: code, channel/sensor, value (kPa or None)."""

    code: int
    channel: int
    value: float | None

    @property
    def name(self) -> str:
        return FAULT_NAMES.get(self.code, str(self.code))

    def as_dict(self) -> dict:
        return {"code": self.code, "name": self.name, "channel": self.channel,
                "value": self.value}


class Rig(Session):
    """Connection to the rig. Use as a context manager; it vents and closes on exit.

    Args (besides :class:`Session`'s):
        max_kpa: host-side limit for set-points (kPa); ``None`` = the device's ``max_kpa``.
            Above the device's limit is refused at :meth:`connect` (``ValueError``).
        restore_setpoint: after the device vented on its own (lost link or heartbeats)
            re-send the last set-point; False leaves the channels vented.
    """

    def __init__(self, url: str | None = None, *, max_kpa: float | None = None,
                 port_file: str | Path | None = None, restore_setpoint: bool = True,
                 **session) -> None:
        if max_kpa is not None and not (math.isfinite(max_kpa) and max_kpa > 0):
            raise ValueError(f"max_kpa = {max_kpa} is not allowed: need > 0 kPa")
        super().__init__(url, port_file=port_file, **session)
        self.requested_max_kpa = max_kpa
        self.restore_setpoint = restore_setpoint
        self.info: RigInfo | None = None
        self.last_targets_kpa: tuple[float, float, float] = (0.0, 0.0, 0.0)
        self.last_applied_t_us = 0  # device clock (u32 us) when the last set-point took effect
        self.latched: Latch | None = None
        self._setpoint_lock = threading.Lock()
        self._vented_on_close = False

    # -- connection ---------------------------------------------------------------------------
    @property
    def max_kpa(self) -> float:
        if self.info is None:
            raise LinkLostError("not connected: call connect() first")
        return self.info.host_max_kpa

    def connect(self, timeout_s: float = 2.0) -> RigInfo:
        """Open the port, handshake and check the host limit against the device's."""
        info = self.open_session(timeout_s)
        host_max = info.max_kpa if self.requested_max_kpa is None else self.requested_max_kpa
        if host_max > info.max_kpa:
            self.close_session()
            raise ValueError(
                f"max_kpa = {host_max:g} is not allowed: above the device's limit "
                f"{info.max_kpa:g} kPa"
            )
        self.info = RigInfo(
            info.firmware_version, info.protocol_version, float(info.max_kpa), float(host_max),
            int(info.sample_rate_hz), int(info.max_sample_rate_hz),
            int(info.heartbeat_timeout_ms), float(info.slew_kpa_per_s),
        )
        return self.info

    def close(self) -> None:
        """Vent (best effort, also on a broken link), stop the threads, close the port."""
        if self._closed:
            return
        try:
            if self.connected:
                with contextlib.suppress(Exception):
                    # retry for 1 s at most: past that the device's watchdog vents anyway
                    self.vent(timeout_s=0.2, link_timeout_s=1.0)
                    self._vented_on_close = True
            if not self._vented_on_close and self.transport.is_open:
                # no ACK possible: fire the frame anyway, the watchdog vents within 0.5 s
                with contextlib.suppress(Exception):
                    self._send(Vent(0x07), None)
        finally:
            self.close_session()

    def __enter__(self) -> Rig:
        if self.info is None:
            self.connect()
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # -- commands -----------------------------------------------------------------------------
    def command(self, msg: Message, timeout_s: float | None = None,
                link_timeout_s: float | None = None) -> Ack:
        """Send any command and wait for its ACK (see :meth:`Session.request`)."""
        return self.request(msg, timeout_s, link_timeout_s).ack

    def set_pressure(self, targets_kpa, timeout_s: float | None = None) -> Ack:
        """Command channel targets (kPa); refused with ``ValueError`` above ``max_kpa``.

        Sets ``last_applied_t_us``: the device time the targets took effect. When the ACK
        of an earlier try was lost, the device applied that try and answers the repeat with
        ACK(UNCHANGED); STATUS then names the try and its time.
        """
        targets = check_setpoints(targets_kpa, self.max_kpa)
        with self._setpoint_lock:  # ordered with a concurrent restore (see _restore)
            reply = self.request(SetPressure(targets), timeout_s)
            applied = reply.t_us
            if reply.ack.unchanged and len(reply.seqs) > 1:
                status = self._query_status()
                if status is not None and status.setpoint_seq in reply.seqs:
                    applied = status.setpoint_t_us
            self.last_targets_kpa = targets
            self.last_applied_t_us = applied
        return reply.ack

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
        """RESET_FAULT; ``CommandRefusedError`` (FAULT_PERSISTS) while the cause remains."""
        ack = self.command(ResetFault())
        self.latched = None
        return ack

    def set_rate(self, rate_hz: int) -> Ack:
        """SAMPLE rate in Hz (0 stops the stream), up to the device's maximum."""
        limit = self.info.max_sample_rate_hz if self.info else limits.MAX_SAMPLE_RATE_HZ
        if not 0 <= rate_hz <= limit:
            raise ValueError(f"rate_hz = {rate_hz} is not allowed: 0 to {limit} Hz")
        return self.command(SetRate(int(rate_hz)))

    def status(self, timeout_s: float = 2.0) -> Status:
        """The device's STATUS (latched fault, controller, rate, set-point and its time)."""
        status = self._query_status(timeout_s)
        if status is None:
            raise LinkLostError(f"no STATUS within {timeout_s} s")
        if status.latched_code:
            self.latched = Latch(status.latched_code, status.latched_channel,
                                 self.latched.value if self.latched else None)
        else:
            self.latched = None
        return status

    def _query_status(self, timeout_s: float = 1.0) -> Status | None:
        """GET_STATUS -> ACK, then STATUS; None from a device without it (NAK UNKNOWN_TYPE)."""
        try:
            reply = self.request(GetStatus(), link_timeout_s=timeout_s)
        except (CommandRefusedError, LinkLostError):
            return None
        return self.wait_status(reply.seqs, timeout_s)

    # -- the device's own actions -------------------------------------------------------------
    def _on_fault(self, msg: Fault, value: float | None) -> None:
        if msg.code in _LATCHING and (msg.code == wire.FAULT_OVER_PRESSURE
                                      or msg.channel <= wire.SENSOR_PRESSURE_0 + 2):
            self.latched = Latch(msg.code, msg.channel, value)
        elif msg.code == wire.FAULT_CLEARED and self.latched is not None \
                and value == self.latched.code:
            self.latched = None
        super()._on_fault(msg, value)

    def _device_vented(self) -> None:
        """The device vented on its own: a new generation, and maybe restore the set-point."""
        super()._device_vented()
        if self.restore_setpoint and any(self.last_targets_kpa):
            threading.Thread(target=self._restore, daemon=True).start()

    def _restore(self) -> None:
        with self._setpoint_lock, contextlib.suppress(Exception):
            if any(self.last_targets_kpa) and self.latched is None:
                self.request(SetPressure(self.last_targets_kpa))
                self._emit("note", {"restored_setpoint_kpa": list(self.last_targets_kpa)})
