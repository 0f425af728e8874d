"""Typed messages for the host side: one frozen dataclass per message type.

``encode(msg, seq, t_us) -> bytes`` gives the framed wire bytes (COBS + 0x00);
``decode(wire_bytes) -> (Header, message)`` checks COBS, CRC, type and payload length and
raises a typed :class:`~hardware.protocol.framing.ProtocolError` subclass, never a crash;
``decode_frame(frame)`` does the same for a :class:`Frame` from the streaming decoder.
The layouts themselves live in ``wire.py`` (shared with the firmware); PROTOCOL.md
documents them byte by byte.
"""

from __future__ import annotations

import math
import struct
from dataclasses import astuple, dataclass
from typing import ClassVar

from hardware.protocol import wire
from hardware.protocol.framing import Frame, FrameError, ProtocolError, pack_frame, unpack_frame

__all__ = [
    "MESSAGE_CLASSES",
    "Ack",
    "BadPayloadError",
    "Fault",
    "FrameError",
    "GetStatus",
    "Header",
    "Heartbeat",
    "Hello",
    "Info",
    "Message",
    "Nak",
    "ProtocolError",
    "ResetFault",
    "Sample",
    "SetPressure",
    "SetRate",
    "Status",
    "UnknownMessageTypeError",
    "Vent",
    "decode",
    "decode_frame",
    "encode",
]


class UnknownMessageTypeError(ProtocolError):
    """A CRC-valid frame whose message type this protocol version does not define."""

    def __init__(self, msg_type: int) -> None:
        super().__init__(f"unknown message type 0x{msg_type:02X}")
        self.msg_type = msg_type


class BadPayloadError(ProtocolError):
    """A CRC-valid frame of a known type whose payload has the wrong length or content."""


class VersionMismatchError(ProtocolError):
    """A CRC-valid frame with another protocol version than ours."""

    def __init__(self, version: int) -> None:
        super().__init__(
            f"protocol version {version} is not supported: this side speaks "
            f"version {wire.PROTOCOL_VERSION}"
        )
        self.version = version


@dataclass(frozen=True)
class Header:
    """Frame header: protocol version, message type, sender's sequence number (u16, wraps)
    and sender's timestamp in microseconds (u32, wraps every 4294.97 s)."""

    version: int
    msg_type: int
    seq: int
    t_us: int


@dataclass(frozen=True)
class Message:
    """Base class; ``TYPE`` is the message type code of the subclass."""

    TYPE: ClassVar[int] = -1

    def values(self) -> tuple:
        """Field values in wire order (nested tuples flattened)."""
        flat: list = []
        for value in astuple(self):
            if isinstance(value, tuple):
                flat.extend(value)
            else:
                flat.append(value)
        return tuple(flat)


@dataclass(frozen=True)
class Hello(Message):
    """Host opens a session; the device answers ACK then INFO."""

    TYPE: ClassVar[int] = wire.HELLO


@dataclass(frozen=True)
class SetPressure(Message):
    """Target pressures of the three channels in kPa (gauge)."""

    TYPE: ClassVar[int] = wire.SET_PRESSURE
    target_kpa: tuple[float, float, float]


@dataclass(frozen=True)
class Vent(Message):
    """Open the vent valves of the channels in ``channel_mask`` (bit i = channel i)."""

    TYPE: ClassVar[int] = wire.VENT
    channel_mask: int = 0x07


@dataclass(frozen=True)
class ResetFault(Message):
    """Clear a latched fault (refused while its condition persists)."""

    TYPE: ClassVar[int] = wire.RESET_FAULT


@dataclass(frozen=True)
class Heartbeat(Message):
    """Keeps the device's link watchdog (500 ms) from venting."""

    TYPE: ClassVar[int] = wire.HEARTBEAT


@dataclass(frozen=True)
class SetRate(Message):
    """SAMPLE stream rate in Hz: 0 (stop) or 1 ... max_sample_rate_hz."""

    TYPE: ClassVar[int] = wire.SET_RATE
    rate_hz: int


@dataclass(frozen=True)
class GetStatus(Message):
    """Ask for a STATUS frame (allowed from any host, also one that is not the controller)."""

    TYPE: ClassVar[int] = wire.GET_STATUS


@dataclass(frozen=True)
class Info(Message):
    """The device's identity and limits, sent after the ACK of a HELLO."""

    TYPE: ClassVar[int] = wire.INFO
    protocol_version: int
    n_channels: int
    n_force: int
    flags: int
    max_kpa: float
    overpressure_margin_kpa: float
    slew_kpa_per_s: float
    sample_rate_hz: int
    max_sample_rate_hz: int
    heartbeat_timeout_ms: int
    control_rate_hz: int
    firmware_version: str


@dataclass(frozen=True)
class Ack(Message):
    """The host frame ``acked_seq`` (of type ``acked_type``) was accepted."""

    TYPE: ClassVar[int] = wire.ACK
    acked_seq: int
    acked_type: int
    flags: int = 0

    @property
    def clamped(self) -> bool:
        return bool(self.flags & wire.ACK_CLAMPED)

    @property
    def unchanged(self) -> bool:
        """SET_PRESSURE: the targets were already in effect (an earlier try was applied)."""
        return bool(self.flags & wire.ACK_UNCHANGED)


@dataclass(frozen=True)
class Nak(Message):
    """The host frame ``acked_seq`` was refused for ``reason`` (wire.NAK_*)."""

    TYPE: ClassVar[int] = wire.NAK
    acked_seq: int
    acked_type: int
    reason: int


@dataclass(frozen=True)
class Sample(Message):
    """One sensor sample; the header's ``t_us`` is when it was taken."""

    TYPE: ClassVar[int] = wire.SAMPLE
    pressure_kpa: tuple[float, float, float]
    distance_mm: float  # NaN: no echo (ultrasonic drop-out) or sensor failed
    gyro_dps: tuple[float, float, float]
    accel_mps2: tuple[float, float, float]
    force_raw: tuple[int, int, int]
    valve_bits: int
    status_bits: int


@dataclass(frozen=True)
class Fault(Message):
    """A fault began (code != 0) or ended (code 0, FAULT_CLEARED)."""

    TYPE: ClassVar[int] = wire.FAULT
    code: int
    channel: int
    value: float = math.nan


@dataclass(frozen=True)
class Status(Message):
    """The device's state, the answer to GET_STATUS (after its ACK).

    ``setpoint_seq``/``setpoint_t_us``: the host seq of the SET_PRESSURE that put the present
    targets into effect and the device time (u32 us) it did so: when a point really began.
    """

    TYPE: ClassVar[int] = wire.STATUS
    request_seq: int  # the host seq of the GET_STATUS it answers
    latched_code: int
    latched_channel: int
    status_bits: int
    control_bits: int
    sample_rate_hz: int
    setpoint_seq: int
    setpoint_t_us: int
    target_kpa: tuple[float, float, float]

    @property
    def controller(self) -> str:
        """``"you"``, ``"other"`` or ``"none"``."""
        if self.control_bits & wire.CONTROL_YOU:
            return "you"
        return "other" if self.control_bits & wire.CONTROL_OTHER else "none"


MESSAGE_CLASSES: dict[int, type[Message]] = {
    cls.TYPE: cls
    for cls in (Hello, SetPressure, Vent, ResetFault, Heartbeat, SetRate, GetStatus, Info, Ack,
                Nak, Sample, Fault, Status)
}

#: Fields that are triples on the wire, per class.
_TRIPLES = {"target_kpa", "pressure_kpa", "gyro_dps", "accel_mps2", "force_raw"}


def encode(msg: Message, seq: int, t_us: int, version: int = wire.PROTOCOL_VERSION) -> bytes:
    """Wire bytes of ``msg`` (COBS-stuffed, 0x00-terminated) with the given header fields."""
    try:
        payload = wire.pack_payload(msg.TYPE, msg.values())
    except (struct.error, TypeError) as exc:
        raise BadPayloadError(f"{type(msg).__name__}: cannot pack {msg!r}: {exc}") from exc
    return pack_frame(version, msg.TYPE, seq, t_us, payload)


def _build(cls: type[Message], values: tuple) -> Message:
    names = [f for f in cls.__dataclass_fields__ if f != "TYPE"]
    kwargs = {}
    i = 0
    for name in names:
        if name in _TRIPLES:
            kwargs[name] = tuple(values[i : i + 3])
            i += 3
        else:
            kwargs[name] = values[i]
            i += 1
    return cls(**kwargs)


def decode_frame(frame: Frame, check_version: bool = True) -> Message:
    """Typed message of a CRC-checked :class:`Frame`."""
    if check_version and frame.version != wire.PROTOCOL_VERSION:
        raise VersionMismatchError(frame.version)
    cls = MESSAGE_CLASSES.get(frame.msg_type)
    if cls is None:
        raise UnknownMessageTypeError(frame.msg_type)
    try:
        values = wire.unpack_payload(frame.msg_type, frame.payload)
    except (ValueError, UnicodeError) as exc:
        raise BadPayloadError(str(exc)) from exc
    return _build(cls, values)


def decode(data: bytes, check_version: bool = True) -> tuple[Header, Message]:
    """Header and typed message of one wire frame (with or without its trailing 0x00)."""
    frame = unpack_frame(data)
    header = Header(frame.version, frame.msg_type, frame.seq, frame.t_us)
    return header, decode_frame(frame, check_version=check_version)
