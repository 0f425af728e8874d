"""Message type codes, payload layouts, fault codes and NAK reasons (PROTOCOL.md section 3).

MicroPython-compatible: the firmware packs and unpacks payloads with these very formats;
the host wraps them in typed dataclasses (``messages.py``). Everything is little-endian.
Pressures are float32 kPa, distance float32 mm (NaN = no echo), gyro float32 deg/s,
acceleration float32 m/s^2, force-sensor readings raw ADC counts u16.
"""

import struct

PROTOCOL_VERSION = 1

# --- message types: host -> device (0x01-0x7F) ---------------------------------------------
HELLO = 0x01
SET_PRESSURE = 0x02
VENT = 0x03
RESET_FAULT = 0x04
HEARTBEAT = 0x05
SET_RATE = 0x06
GET_STATUS = 0x07
# --- message types: device -> host (0x80-0xFF) ---------------------------------------------
INFO = 0x81
ACK = 0x82
NAK = 0x83
SAMPLE = 0x84
FAULT = 0x85
STATUS = 0x86

HOST_TYPES = (HELLO, SET_PRESSURE, VENT, RESET_FAULT, HEARTBEAT, SET_RATE, GET_STATUS)
DEVICE_TYPES = (INFO, ACK, NAK, SAMPLE, FAULT, STATUS)
#: Commands that change the device's state: only its one controller may send them.
CONTROL_TYPES = (SET_PRESSURE, VENT, RESET_FAULT, SET_RATE)

#: Fixed-size payload formats. INFO has a fixed part followed by the firmware version string.
PAYLOAD_FORMATS = {
    HELLO: "<",
    SET_PRESSURE: "<3f",  # target_kpa[3]
    VENT: "<B",  # channel mask, bit i = channel i
    RESET_FAULT: "<",
    HEARTBEAT: "<",
    SET_RATE: "<H",  # sample rate in Hz, 0 = stop streaming
    GET_STATUS: "<",
    INFO: "<BBBBfffHHHHB",  # + fw_version (ASCII, length given by the last u8)
    ACK: "<HBB",  # acked seq, acked type, flags
    NAK: "<HBB",  # acked seq, acked type, reason
    # pressure_kpa[3], distance_mm, gyro_dps[3], accel_mps2[3], force_raw[3], valve bits, status
    SAMPLE: "<3ff3f3f3HBB",
    FAULT: "<BBf",  # code, channel/sensor id, value
    # GET_STATUS's host seq, latched code, latched channel, status bits, control bits, sample
    # rate, set-point's host seq, set-point's device time (u32 us), target_kpa[3]
    STATUS: "<HBBBBHHI3f",
}

NAMES = {
    HELLO: "HELLO",
    SET_PRESSURE: "SET_PRESSURE",
    VENT: "VENT",
    RESET_FAULT: "RESET_FAULT",
    HEARTBEAT: "HEARTBEAT",
    SET_RATE: "SET_RATE",
    GET_STATUS: "GET_STATUS",
    INFO: "INFO",
    ACK: "ACK",
    NAK: "NAK",
    SAMPLE: "SAMPLE",
    FAULT: "FAULT",
    STATUS: "STATUS",
}

# --- ACK flags ------------------------------------------------------------------------------
ACK_CLAMPED = 0x01  # a SET_PRESSURE target was clamped into [0, max_kpa]
ACK_UNCHANGED = 0x02  # SET_PRESSURE: these targets were already in effect (a repeated command)

# --- NAK reasons ----------------------------------------------------------------------------
NAK_BAD_VERSION = 1  # frame's protocol version differs from the device's
NAK_UNKNOWN_TYPE = 2  # message type not defined (or a device->host type sent to the device)
NAK_BAD_LENGTH = 3  # payload length does not match the type's layout
NAK_BAD_VALUE = 4  # a field is out of range or not finite
NAK_FAULT_LATCHED = 5  # SET_PRESSURE refused: a latched fault must be reset first
NAK_FAULT_PERSISTS = 6  # RESET_FAULT refused: the fault's condition is still present
NAK_NOT_CONTROLLER = 7  # a state-changing command from a host that is not the controller

# --- STATUS control bits --------------------------------------------------------------------
CONTROL_YOU = 0x01  # the asking host is the device's controller
CONTROL_OTHER = 0x02  # another host is the device's controller

# --- fault codes (FAULT message) ------------------------------------------------------------
FAULT_CLEARED = 0  # the fault named by `channel` is over (value = old fault code)
FAULT_OVER_PRESSURE = 1  # latching; value = measured kPa
FAULT_HEARTBEAT_LOST = 2  # not latching; value = ms since the last valid host frame
FAULT_SENSOR_FAILED = 3  # pressure sensors latch, others do not; channel = sensor id

#: Sensor ids used as FAULT.channel with FAULT_SENSOR_FAILED.
SENSOR_PRESSURE_0 = 0  # 0, 1, 2: pressure sensors of channels 0-2
SENSOR_DISTANCE = 3
SENSOR_IMU = 4
SENSOR_FORCE_0 = 5  # 5, 6, 7: force sensors 0-2
CHANNEL_NONE = 0xFF

# --- SAMPLE bit fields ----------------------------------------------------------------------
VALVE_INLET_BIT = 0  # bit (0 + ch): channel ch's proportional valve commanded open
VALVE_VENT_BIT = 3  # bit (3 + ch): channel ch's vent valve open
STATUS_FAULT_LATCHED = 0x01
STATUS_HEARTBEAT_LOST = 0x02
STATUS_DISTANCE_FAILED = 0x04
STATUS_IMU_FAILED = 0x08
STATUS_FORCE_FAILED = 0x10
STATUS_OVERRUN = 0x20  # the device skipped sample slots since the previous SAMPLE

INFO_FIXED_SIZE = struct.calcsize(PAYLOAD_FORMATS[INFO])


def pack_payload(msg_type, values):
    """Pack a tuple of field values (in layout order) into payload bytes.

    INFO's last value is the firmware version string; its length byte is added here.
    """
    if msg_type == INFO:
        fw = values[-1].encode() if isinstance(values[-1], str) else bytes(values[-1])
        fixed = list(values[:-1])
        fixed.append(len(fw))
        return struct.pack(PAYLOAD_FORMATS[INFO], *fixed) + fw
    return struct.pack(PAYLOAD_FORMATS[msg_type], *values)


def unpack_payload(msg_type, payload):
    """Inverse of :func:`pack_payload`: a flat tuple of field values.

    Raises KeyError for an unknown type and ValueError for a wrong payload length.
    """
    fmt = PAYLOAD_FORMATS[msg_type]
    if msg_type == INFO:
        if len(payload) < INFO_FIXED_SIZE:
            raise ValueError(f"INFO payload of {len(payload)} bytes is too short")
        fixed = struct.unpack(fmt, payload[:INFO_FIXED_SIZE])
        fw = bytes(payload[INFO_FIXED_SIZE:])
        if len(fw) != fixed[-1]:
            raise ValueError(f"INFO version string length {len(fw)} != {fixed[-1]}")
        values = list(fixed[:-1])
        values.append(fw.decode())
        return tuple(values)
    size = struct.calcsize(fmt)
    if len(payload) != size:
        raise ValueError(
            f"{NAMES[msg_type]} payload of {len(payload)} bytes, expected {size}"
        )
    return struct.unpack(fmt, payload)
