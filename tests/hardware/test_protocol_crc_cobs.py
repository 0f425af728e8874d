"""CRC-16/CCITT-FALSE and COBS against published vectors and the reference packages."""

from __future__ import annotations

import struct

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hardware.protocol.crc import crc16
from hardware.protocol.framing import FrameError, cobs_decode, cobs_encode, pack_frame

# CRC catalogue (reveng.sourceforge.io, CRC-16/IBM-3740 a.k.a. CCITT-FALSE): check=0x29b1.
CRC_VECTORS = [
    (b"123456789", 0x29B1),
    (b"", 0xFFFF),
]

# Wikipedia "Consistent Overhead Byte Stuffing", examples 1-9 (without the delimiter).
COBS_VECTORS = [
    (b"\x00", b"\x01\x01"),
    (b"\x00\x00", b"\x01\x01\x01"),
    (b"\x00\x11\x00", b"\x01\x02\x11\x01"),
    (b"\x11\x22\x00\x33", b"\x03\x11\x22\x02\x33"),
    (b"\x11\x22\x33\x44", b"\x05\x11\x22\x33\x44"),
    (b"\x11\x00\x00\x00", b"\x02\x11\x01\x01\x01"),
    (bytes(range(1, 255)), b"\xff" + bytes(range(1, 255))),
    (bytes(range(0, 255)), b"\x01\xff" + bytes(range(1, 255))),
    (bytes(range(1, 256)), b"\xff" + bytes(range(1, 255)) + b"\x02\xff"),
    (bytes(range(2, 256)) + b"\x00", b"\xff" + bytes(range(2, 256)) + b"\x01\x01"),
    (bytes(range(3, 256)) + b"\x00\x01", b"\xfe" + bytes(range(3, 256)) + b"\x02\x01"),
]


@pytest.mark.parametrize(("data", "expected"), CRC_VECTORS)
def test_crc_catalogue_vectors(data, expected):
    assert crc16(data) == expected


def test_crc_running_equals_one_shot():
    assert crc16(b"56789", crc16(b"1234")) == 0x29B1


def _bitwise_crc(data: bytes) -> int:
    """Textbook MSB-first bitwise CRC (poly 0x1021, init 0xFFFF): independent of the table."""
    crc = 0xFFFF
    for byte in data:
        crc ^= byte << 8
        for _ in range(8):
            crc = ((crc << 1) ^ 0x1021) & 0xFFFF if crc & 0x8000 else (crc << 1) & 0xFFFF
    return crc


@given(st.binary(max_size=300))
def test_crc_matches_bitwise_definition(data):
    assert crc16(data) == _bitwise_crc(data)


@given(st.binary(max_size=300))
def test_crc_matches_crcmod(data):
    crcmod = pytest.importorskip("crcmod.predefined")
    assert crc16(data) == crcmod.mkCrcFun("crc-ccitt-false")(data)


@pytest.mark.parametrize(("data", "encoded"), COBS_VECTORS)
def test_cobs_wikipedia_vectors(data, encoded):
    assert cobs_encode(data) == encoded
    assert cobs_decode(encoded) == data


@given(st.binary(max_size=700))
def test_cobs_round_trip_has_no_zero(data):
    encoded = cobs_encode(data)
    assert b"\x00" not in encoded
    assert len(encoded) <= len(data) + len(data) // 254 + 1
    assert cobs_decode(encoded) == data


@settings(max_examples=200)
@given(st.binary(max_size=700))
def test_cobs_matches_reference_package(data):
    cobs = pytest.importorskip("cobs.cobs")
    assert cobs_encode(data) == cobs.encode(data)
    assert cobs_decode(cobs.encode(data)) == data


@pytest.mark.parametrize("bad", [b"\x00", b"\x05\x11", b"\x03\x11\x00"])
def test_cobs_decode_rejects_malformed(bad):
    with pytest.raises(FrameError):
        cobs_decode(bad)


def test_protocol_md_examples_are_the_wire_bytes():
    """The two frames printed in PROTOCOL.md, rebuilt by hand from the documented layout."""
    body = struct.pack("<BBHI", 1, 0x05, 1, 0x01020304)
    body += struct.pack("<H", _bitwise_crc(body))
    assert pack_frame(1, 0x05, 1, 0x01020304, b"") == cobs_encode(body) + b"\x00"
    assert pack_frame(1, 0x05, 1, 0x01020304, b"").hex(" ") == "04 01 05 01 07 04 03 02 01 08 af 00"
    payload = struct.pack("<3f", 10.0, 20.0, 30.0)
    assert pack_frame(1, 0x02, 2, 1000, payload).hex(" ") == (
        "04 01 02 02 03 e8 03 01 01 01 03 20 41 01 03 a0 41 01 05 f0 41 78 33 00"
    )
    with open(__import__("hardware").__path__[0] + "/PROTOCOL.md") as handle:
        doc = handle.read()
    assert "04 01 05 01 07 04 03 02 01 08 af 00" in doc
    assert "04 01 02 02 03 e8 03 01 01 01 03 20 41 01 03 a0 41 01 05 f0 41 78 33 00" in doc
