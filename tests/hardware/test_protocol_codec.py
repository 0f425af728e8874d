"""Message codec: round trips of every message, typed errors, and a fuzzed stream decoder."""

from __future__ import annotations

import math
import struct

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hardware.protocol import messages as m
from hardware.protocol import wire
from hardware.protocol.crc import crc16
from hardware.protocol.framing import (
    MAX_ENCODED,
    FrameDecoder,
    FrameError,
    cobs_encode,
    pack_frame,
)

f32 = st.floats(width=32, allow_nan=False)
u8 = st.integers(0, 255)
u16 = st.integers(0, 0xFFFF)
triple_f = st.tuples(f32, f32, f32)

MESSAGES = st.one_of(
    st.just(m.Hello()),
    st.builds(m.SetPressure, triple_f),
    st.builds(m.Vent, u8),
    st.just(m.ResetFault()),
    st.just(m.Heartbeat()),
    st.builds(m.SetRate, u16),
    st.builds(
        m.Info,
        u8,
        u8,
        u8,
        u8,
        f32,
        f32,
        f32,
        u16,
        u16,
        u16,
        u16,
        st.text(alphabet="abcdefghijklmnopqrstuvwxyz0123456789 .-()", max_size=60),
    ),
    st.builds(m.Ack, u16, u8, u8),
    st.builds(m.Nak, u16, u8, u8),
    st.builds(m.Sample, triple_f, f32, triple_f, triple_f, st.tuples(u16, u16, u16), u8, u8),
    st.builds(m.Fault, u8, u8, f32),
)


@settings(max_examples=300)
@given(MESSAGES, st.integers(0, 0xFFFF), st.integers(0, 0xFFFFFFFF))
def test_every_message_round_trips(msg, seq, t_us):
    wire_bytes = m.encode(msg, seq, t_us)
    assert wire_bytes.endswith(b"\x00") and b"\x00" not in wire_bytes[:-1]
    header, decoded = m.decode(wire_bytes)
    assert header == m.Header(wire.PROTOCOL_VERSION, msg.TYPE, seq, t_us)
    assert decoded == msg


def test_every_type_has_a_class_and_a_layout():
    for code in (*wire.HOST_TYPES, *wire.DEVICE_TYPES):
        assert code in m.MESSAGE_CLASSES and code in wire.PAYLOAD_FORMATS
    assert set(wire.HOST_TYPES).isdisjoint(wire.DEVICE_TYPES)
    assert all(c < 0x80 for c in wire.HOST_TYPES) and all(c >= 0x80 for c in wire.DEVICE_TYPES)


def test_sample_layout_is_the_documented_48_bytes():
    s = m.Sample(
        (1.5, 2.5, 3.5), 75.0, (0.1, 0.2, 0.3), (0.0, 0.0, 9.80665), (10, 20, 4095), 0x38, 0x02
    )
    payload = wire.pack_payload(wire.SAMPLE, s.values())
    assert len(payload) == 48
    assert struct.unpack_from("<f", payload, 12)[0] == 75.0  # distance at offset 12
    assert struct.unpack_from("<3H", payload, 40) == (10, 20, 4095)  # force at offset 40
    assert payload[46] == 0x38 and payload[47] == 0x02


def test_nan_survives_as_nan():
    _, s = m.decode(
        m.encode(m.Sample((0, 0, 0), math.nan, (0, 0, 0), (0, 0, 0), (0, 0, 0), 0, 0), 1, 1)
    )
    assert math.isnan(s.distance_mm)


def test_seq_and_time_wrap():
    header, _ = m.decode(m.encode(m.Heartbeat(), 0x10001, 2**32 + 5))
    assert (header.seq, header.t_us) == (1, 5)


def test_unknown_type_is_a_typed_error():
    frame = pack_frame(wire.PROTOCOL_VERSION, 0x7E, 3, 0, b"")
    with pytest.raises(m.UnknownMessageTypeError) as info:
        m.decode(frame)
    assert info.value.msg_type == 0x7E


def test_bad_length_is_a_typed_error():
    frame = pack_frame(wire.PROTOCOL_VERSION, wire.SET_PRESSURE, 3, 0, b"\x00" * 11)
    with pytest.raises(m.BadPayloadError, match="12"):
        m.decode(frame)


def test_wrong_version_is_a_typed_error():
    with pytest.raises(m.VersionMismatchError):
        m.decode(m.encode(m.Hello(), 0, 0, version=2))


def test_bad_crc_is_a_frame_error():
    good = bytearray(m.encode(m.Heartbeat(), 1, 2))
    good[3] ^= 0x40
    with pytest.raises(FrameError):
        m.decode(bytes(good))


def _chunks(stream: bytes) -> set[bytes]:
    return {c for c in stream.split(b"\x00") if c}


def _assert_decoded_frames_are_crc_valid(stream: bytes, frames) -> None:
    """Each decoded frame must be the exact COBS image of a CRC-valid body in the input:
    re-encoding it (CRC computed afresh) must give one of the input's chunks."""
    chunks = _chunks(stream)
    for f in frames:
        body = struct.pack("<BBHI", f.version, f.msg_type, f.seq, f.t_us) + f.payload
        body += struct.pack("<H", crc16(body))
        assert cobs_encode(body) in chunks


@settings(max_examples=400)
@given(st.lists(st.binary(max_size=80), max_size=8))
def test_random_bytes_never_crash_nor_yield_bad_frames(pieces):
    decoder = FrameDecoder()
    stream = b"".join(pieces)
    frames = []
    for piece in pieces:  # fed in arbitrary chunks
        frames += decoder.feed(piece)
    _assert_decoded_frames_are_crc_valid(stream, frames)


@settings(max_examples=300)
@given(
    st.lists(MESSAGES, min_size=1, max_size=12),
    st.lists(
        st.tuples(
            st.sampled_from(["flip", "insert", "delete"]),
            st.integers(0, 10**6),
            st.integers(1, 255),
        ),
        max_size=6,
    ),
    st.integers(1, 64),
)
def test_mutated_streams_resynchronise(msgs, mutations, chunk):
    frames_wire = [m.encode(msg, i, 1000 * i) for i, msg in enumerate(msgs)]
    stream = bytearray(b"".join(frames_wire))
    for kind, pos, value in mutations:
        pos %= len(stream) + 1
        if kind == "insert":
            stream.insert(pos, value)
        elif pos < len(stream):
            if kind == "flip":
                stream[pos] ^= value
            else:
                del stream[pos]
    stream = bytes(stream)
    decoder = FrameDecoder()
    frames = []
    for i in range(0, len(stream), chunk):
        frames += decoder.feed(stream[i : i + chunk])
    _assert_decoded_frames_are_crc_valid(stream, frames)
    # Every original frame that survived intact between two delimiters is recovered.
    terminated = set((b"\x00" + stream).split(b"\x00")[:-1])  # chunks followed by 0x00
    intact = [w for w in frames_wire if w[:-1] in terminated]
    decoded = {(f.seq, f.msg_type) for f in frames}
    for w in intact:
        header, _ = m.decode(w)
        assert (header.seq, header.msg_type) in decoded
    assert decoder.frames == len(frames)


def test_decoder_counts_and_skips_oversize_runs():
    decoder = FrameDecoder()
    good = m.encode(m.Heartbeat(), 7, 0)
    frames = decoder.feed(b"\x01" * (MAX_ENCODED + 50) + b"\x00" + good)
    assert [f.seq for f in frames] == [7]
    assert decoder.oversize_frames == 1


def test_decoder_counts_crc_errors_and_ignores_empty_frames():
    decoder = FrameDecoder()
    bad = bytearray(m.encode(m.Heartbeat(), 1, 0))
    bad[2] ^= 0x01
    frames = decoder.feed(b"\x00\x00" + bytes(bad) + m.encode(m.Heartbeat(), 2, 0))
    assert [f.seq for f in frames] == [2]
    assert decoder.crc_errors + decoder.cobs_errors == 1
    assert decoder.errors == 1


def test_unencodable_fields_are_a_typed_error_naming_the_message():
    with pytest.raises(m.BadPayloadError, match="Vent"):
        m.encode(m.Vent(300), 0, 0)
    with pytest.raises(m.BadPayloadError, match="SetRate"):
        m.encode(m.SetRate(-1), 0, 0)
