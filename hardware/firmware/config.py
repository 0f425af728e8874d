"""Firmware configuration: limits, controller gains, rates (defaults in PROTOCOL.md section 4).

MicroPython-compatible. ``validate()`` raises ValueError naming the field, its value and the
allowed range, so the simulator's CLI can surface it before starting.
"""

import math

try:
    import hardware.limits as limits
except ImportError:  # flat file layout on a board
    import limits

FIRMWARE_VERSION = "pasoro-fw 1.0.0"


class FirmwareConfig:
    """All tunables of the device. Pressures in kPa, times in ms/us, rates in Hz."""

    def __init__(self, **overrides):
        self.max_kpa = limits.DEVICE_MAX_KPA  # hard limit on target and valve command
        # latch above max_kpa + margin
        self.overpressure_margin_kpa = limits.OVERPRESSURE_MARGIN_KPA
        self.overpressure_ticks = 2  # consecutive control ticks above the limit to latch
        self.slew_kpa_per_s = limits.SLEW_KPA_PER_S  # limit on reference and valve command rates
        self.valve_full_scale_kpa = 100.0  # regulator output at duty 1 (the supply)
        self.kp = 0.3  # PI proportional gain (kPa of command per kPa of error)
        self.ki_per_s = 4.0  # PI integral gain (1/s)
        self.integral_limit_kpa = 10.0  # anti-windup bound on the integral term
        self.control_rate_hz = 1000
        self.sample_rate_hz = limits.BOOT_SAMPLE_RATE_HZ
        self.max_sample_rate_hz = limits.MAX_SAMPLE_RATE_HZ
        self.max_catchup_ms = 50  # a loop later than this skips sample slots (overrun)
        self.heartbeat_timeout_ms = limits.HEARTBEAT_TIMEOUT_MS
        self.distance_timeout_ms = 1000  # no valid echo for this long -> sensor failed
        self.sensor_timeout_ms = 250  # IMU / force sensor silent this long -> failed
        self.firmware_version = FIRMWARE_VERSION
        for key in overrides:
            if not hasattr(self, key):
                raise ValueError(f"firmware config key {key!r} is not known")
            setattr(self, key, overrides[key])
        self.validate()

    def validate(self):
        def need(name, low, high):
            value = getattr(self, name)
            ok = isinstance(value, (int, float)) and math.isfinite(value)
            if not ok or value < low or value > high:
                raise ValueError(f"{name} = {value!r} is not allowed: must be in [{low}, {high}]")

        need("max_kpa", limits.MIN_MAX_KPA, limits.CEILING_KPA)
        need("overpressure_margin_kpa", 0.1, 100.0)
        need("overpressure_ticks", 1, 100)
        need("slew_kpa_per_s", limits.MIN_SLEW_KPA_PER_S, limits.MAX_SLEW_KPA_PER_S)
        need("valve_full_scale_kpa", self.max_kpa, 1000.0)
        need("kp", 0.0, 10.0)
        need("ki_per_s", 0.0, 1000.0)
        need("integral_limit_kpa", 0.0, 100.0)
        need("control_rate_hz", 100, 5000)
        need("max_sample_rate_hz", 1, limits.MAX_SAMPLE_RATE_HZ)
        need("sample_rate_hz", 0, self.max_sample_rate_hz)
        need("max_catchup_ms", 0, 1000)
        need("heartbeat_timeout_ms", 10, 60000)
        need("distance_timeout_ms", 10, 60000)
        need("sensor_timeout_ms", 10, 60000)
        if len(self.firmware_version.encode()) > 100:
            raise ValueError("firmware_version is longer than 100 bytes")
