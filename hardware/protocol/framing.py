"""Frame layer: header + payload + CRC-16, COBS-stuffed, terminated by one 0x00 byte.

Byte layout (see PROTOCOL.md section 2)::

    body  = version u8 | type u8 | seq u16 | t_us u32 | payload ... | crc16 u16   (little-endian)
    wire  = COBS(body) | 0x00

MicroPython-compatible: ``struct``, ``bytes``/``bytearray`` and plain classes only, no
annotations that need ``typing`` at runtime. The COBS code is checked against the reference
``cobs`` package and the published vectors in ``tests/hardware/test_protocol_crc_cobs.py``.
"""

import struct

try:  # package import on CPython and on a board that carries the package tree
    from hardware.protocol.crc import crc16
except ImportError:  # flat file layout on a board
    from crc import crc16

HEADER_FORMAT = "<BBHI"
HEADER_SIZE = 8
CRC_SIZE = 2
#: Largest body (header + payload + CRC) either side may send; larger frames are errors.
MAX_BODY = 250
#: COBS adds at most one byte per 254 plus one: the largest encoded frame without delimiter.
MAX_ENCODED = MAX_BODY + MAX_BODY // 254 + 1


class ProtocolError(ValueError):
    """Base of every protocol error (a ValueError: bad bytes are bad input)."""


class FrameError(ProtocolError):
    """A frame that is not valid COBS, too short/long, or whose CRC does not match."""


def cobs_encode(data):
    """COBS-encode ``data`` (no delimiter appended). ``b""`` -> ``b"\\x01"``."""
    out = bytearray()
    parts = bytes(data).split(b"\x00")
    last = len(parts) - 1
    for k, part in enumerate(parts):
        full_block = False
        while len(part) >= 254:
            out.append(0xFF)
            out.extend(part[:254])
            part = part[254:]
            full_block = True
        # A block ending exactly at the end of the data needs no trailing code byte.
        if k < last or part or not full_block:
            out.append(len(part) + 1)
            out.extend(part)
    return bytes(out)


def cobs_decode(encoded):
    """Inverse of :func:`cobs_encode`; raises :class:`FrameError` on malformed input."""
    out = bytearray()
    n = len(encoded)
    i = 0
    while i < n:
        code = encoded[i]
        if code == 0:
            raise FrameError("COBS: zero byte inside a frame")
        end = i + code
        if end > n:
            raise FrameError("COBS: block runs past the end of the frame")
        block = encoded[i + 1 : end]
        if 0 in block:
            raise FrameError("COBS: zero byte inside a frame")
        out.extend(block)
        i = end
        if code < 0xFF and i < n:
            out.append(0)
    return bytes(out)


class Frame:
    """One CRC-checked frame: header fields and the raw payload bytes."""

    __slots__ = ("msg_type", "payload", "seq", "t_us", "version")

    def __init__(self, version, msg_type, seq, t_us, payload):
        self.version = version
        self.msg_type = msg_type
        self.seq = seq
        self.t_us = t_us
        self.payload = payload

    def __repr__(self):
        return (
            f"Frame(version={self.version}, msg_type=0x{self.msg_type:02X}, seq={self.seq}, "
            f"t_us={self.t_us}, payload={self.payload!r})"
        )


def pack_frame(version, msg_type, seq, t_us, payload):
    """Build the wire bytes of one frame: COBS(header | payload | CRC) + 0x00.

    ``seq`` is taken modulo 2**16 and ``t_us`` modulo 2**32 (both wrap by design).
    """
    body = bytearray(struct.pack(HEADER_FORMAT, version, msg_type, seq & 0xFFFF, t_us & 0xFFFFFFFF))
    body.extend(payload)
    if len(body) + CRC_SIZE > MAX_BODY:
        raise FrameError(f"frame body of {len(body) + CRC_SIZE} bytes exceeds {MAX_BODY}")
    body.extend(struct.pack("<H", crc16(body)))
    return cobs_encode(body) + b"\x00"


def parse_body(body):
    """Check the CRC of an un-stuffed body and split it into a :class:`Frame`."""
    if len(body) < HEADER_SIZE + CRC_SIZE:
        raise FrameError(f"frame of {len(body)} bytes is shorter than header + CRC")
    if len(body) > MAX_BODY:
        raise FrameError(f"frame of {len(body)} bytes exceeds {MAX_BODY}")
    (expected,) = struct.unpack("<H", body[-CRC_SIZE:])
    if crc16(body[:-CRC_SIZE]) != expected:
        raise FrameError("CRC mismatch")
    version, msg_type, seq, t_us = struct.unpack(HEADER_FORMAT, body[:HEADER_SIZE])
    return Frame(version, msg_type, seq, t_us, bytes(body[HEADER_SIZE:-CRC_SIZE]))


def unpack_frame(data):
    """Parse one wire frame (with or without its trailing 0x00) into a :class:`Frame`."""
    data = bytes(data)
    if data.endswith(b"\x00"):
        data = data[:-1]
    if not data:
        raise FrameError("empty frame")
    return parse_body(cobs_decode(data))


class FrameDecoder:
    """Streaming decoder: ``feed(bytes) -> list of Frame``.

    Never raises on garbage and never returns a frame whose CRC is wrong. Bad frames are
    dropped and counted: ``cobs_errors``, ``crc_errors``, ``short_frames``,
    ``oversize_frames``; ``frames`` counts good ones. After an oversize run the decoder
    discards bytes up to the next delimiter, so it resynchronises on the next frame.
    """

    def __init__(self):
        self._buf = bytearray()
        self._skipping = False
        self.frames = 0
        self.cobs_errors = 0
        self.crc_errors = 0
        self.short_frames = 0
        self.oversize_frames = 0

    @property
    def errors(self):
        """Total number of dropped (bad) frames."""
        return self.cobs_errors + self.crc_errors + self.short_frames + self.oversize_frames

    def feed(self, data):
        frames = []
        data = bytes(data)
        start = 0
        n = len(data)
        while start < n:
            zero = data.find(b"\x00", start)
            chunk_end = n if zero < 0 else zero
            if not self._skipping:
                self._buf.extend(data[start:chunk_end])
                if len(self._buf) > MAX_ENCODED:
                    self.oversize_frames += 1
                    self._skipping = True
                    self._buf = bytearray()
            if zero < 0:
                break
            start = zero + 1
            if self._skipping:
                self._skipping = False
                continue
            if self._buf:
                frame = self._finish(bytes(self._buf))
                self._buf = bytearray()
                if frame is not None:
                    frames.append(frame)
        return frames

    def _finish(self, encoded):
        try:
            body = cobs_decode(encoded)
        except FrameError:
            self.cobs_errors += 1
            return None
        if len(body) < HEADER_SIZE + CRC_SIZE:
            self.short_frames += 1
            return None
        try:
            frame = parse_body(body)
        except FrameError:
            self.crc_errors += 1
            return None
        self.frames += 1
        return frame
