"""CRC-16/CCITT-FALSE (a.k.a. CRC-16/IBM-3740): poly 0x1021, init 0xFFFF, no reflection,
no final XOR. Check value ``crc16(b"123456789") == 0x29B1``.

Table-driven, MicroPython-compatible (ints and a list only); on CPython the same CRC comes
from ``binascii.crc_hqx`` (C, about 50 times faster: it matters at 1 kHz on a loaded host).
Test vectors in PROTOCOL.md and ``tests/hardware/test_protocol_crc_cobs.py`` (checked
there against ``crcmod`` too).
"""

try:
    from binascii import crc_hqx as _crc_hqx  # CRC-CCITT, MSB first, given init: the same CRC
except ImportError:  # MicroPython's binascii has no crc_hqx
    _crc_hqx = None

POLY = 0x1021
INIT = 0xFFFF


def _make_table():
    table = []
    for byte in range(256):
        crc = byte << 8
        for _ in range(8):
            crc = ((crc << 1) ^ POLY) if crc & 0x8000 else (crc << 1)
            crc &= 0xFFFF
        table.append(crc)
    return table


_TABLE = _make_table()


def crc16(data, crc=INIT):
    """CRC-16/CCITT-FALSE of ``data`` (bytes-like); pass ``crc`` to continue a running CRC."""
    if _crc_hqx is not None:
        return _crc_hqx(data, crc)
    table = _TABLE
    for byte in data:
        crc = ((crc << 8) & 0xFFFF) ^ table[(crc >> 8) ^ byte]
    return crc
