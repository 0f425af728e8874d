"""The rig's calibration record (stored as JSON with every run) and the per-sample processor."""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field, replace

import numpy as np
from numpy.typing import ArrayLike

from hardware import limits
from hardware.processing.distance import DistanceFilter, central_length_mm
from hardware.processing.force import ForceCalibration
from hardware.processing.imu import TiltFilter, estimate_gyro_bias, gravity_direction

CALIBRATION_VERSION = 1


@dataclass(frozen=True)
class RigCalibration:
    """Everything the host needs to turn raw SAMPLE fields into alpha, theta, L and forces.

    Attributes:
        gyro_bias_dps: per-axis gyro bias (deg/s), subtracted before integration.
        level_reference: accelerometer direction with the robot straight; ``None`` = sensor
            z is the platform normal.
        tilt_time_constant_s: complementary filter time constant tau (s).
        distance_offset_mm: ultrasonic reading minus true beam length (mm).
        distance_min_mm, distance_max_mm, distance_max_jump_mm: drop-out rejection limits.
        force: per force sensor 1..3 a :class:`ForceCalibration` or ``None`` (raw only).
    """

    gyro_bias_dps: tuple[float, float, float] = (0.0, 0.0, 0.0)
    level_reference: tuple[float, float, float] | None = None
    tilt_time_constant_s: float = 0.5
    distance_offset_mm: float = 0.0
    distance_min_mm: float = 20.0
    distance_max_mm: float = 400.0
    distance_max_jump_mm: float = 15.0
    force: tuple[ForceCalibration | None, ...] = field(default=(None, None, None))

    def to_dict(self) -> dict:
        return {
            "version": CALIBRATION_VERSION,
            "gyro_bias_dps": list(self.gyro_bias_dps),
            "level_reference": None if self.level_reference is None
            else list(self.level_reference),
            "tilt_time_constant_s": self.tilt_time_constant_s,
            "distance_offset_mm": self.distance_offset_mm,
            "distance_min_mm": self.distance_min_mm,
            "distance_max_mm": self.distance_max_mm,
            "distance_max_jump_mm": self.distance_max_jump_mm,
            "force": [None if f is None else f.to_dict() for f in self.force],
        }

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), indent=2)

    @classmethod
    def from_dict(cls, data: dict) -> RigCalibration:
        allowed = set(cls().to_dict())
        unknown = set(data) - allowed
        if unknown:
            raise ValueError(
                f"calibration keys {sorted(unknown)} are not allowed: {sorted(allowed)}"
            )
        if data.get("version", CALIBRATION_VERSION) != CALIBRATION_VERSION:
            raise ValueError(
                f"calibration version = {data['version']} is not allowed: {CALIBRATION_VERSION}"
            )
        force = data.get("force", [None, None, None])
        if len(force) != 3:
            raise ValueError(f"calibration force entries = {len(force)} is not allowed: 3")
        level = data.get("level_reference")
        out = cls(
            gyro_bias_dps=tuple(float(v) for v in data.get("gyro_bias_dps", (0, 0, 0))),
            level_reference=None if level is None else tuple(float(v) for v in level),
            tilt_time_constant_s=float(data.get("tilt_time_constant_s", 0.5)),
            distance_offset_mm=float(data.get("distance_offset_mm", 0.0)),
            distance_min_mm=float(data.get("distance_min_mm", 20.0)),
            distance_max_mm=float(data.get("distance_max_mm", 400.0)),
            distance_max_jump_mm=float(data.get("distance_max_jump_mm", 15.0)),
            force=tuple(None if f is None else ForceCalibration.from_dict(f) for f in force),
        )
        out.processor()  # validates the numeric ranges
        return out

    @classmethod
    def from_json(cls, text: str) -> RigCalibration:
        return cls.from_dict(json.loads(text))

    def with_rest_data(
        self,
        gyro_dps: ArrayLike,
        accel_ms2: ArrayLike,
        distance_mm: ArrayLike | None = None,
        straight_length_mm: float | None = None,
    ) -> RigCalibration:
        """A copy with gyro bias, level reference (and distance offset) from data at rest.

        The robot must be straight and still (no pressure); ``straight_length_mm`` is its
        known central length then, which gives the ultrasonic offset.
        """
        if straight_length_mm is not None and not (
            math.isfinite(straight_length_mm)
            and limits.MIN_LENGTH_MM <= straight_length_mm <= limits.MAX_LENGTH_MM
        ):
            raise ValueError(
                f"straight_length_mm = {straight_length_mm} is not allowed: "
                f"{limits.MIN_LENGTH_MM:g} to {limits.MAX_LENGTH_MM:g} mm"
            )
        bias = estimate_gyro_bias(gyro_dps)
        level = tuple(float(v) for v in gravity_direction(accel_ms2))
        offset = self.distance_offset_mm
        if distance_mm is not None and straight_length_mm is not None:
            d = np.asarray(distance_mm, dtype=float)
            d = d[np.isfinite(d) & (d >= self.distance_min_mm) & (d <= self.distance_max_mm)]
            if d.size == 0:
                raise ValueError("distance_mm at rest has no valid reading: check the sensor")
            offset = float(np.median(d)) - float(straight_length_mm)
        return replace(self, gyro_bias_dps=bias.bias_dps, level_reference=level,
                       distance_offset_mm=offset)

    def processor(self) -> SampleProcessor:
        return SampleProcessor(self)


class SampleProcessor:
    """Stateful conversion of raw samples to (alpha_deg, theta_deg, length_mm, forces_n).

    ``t_us`` is the device timestamp; differences are taken modulo ``2**wrap_bits`` so a
    wrapping 32-bit microsecond counter is handled (gaps longer than one wrap are not).
    """

    def __init__(self, calibration: RigCalibration, wrap_bits: int = 32) -> None:
        self.calibration = calibration
        self.tilt = TiltFilter(
            calibration.tilt_time_constant_s,
            calibration.gyro_bias_dps,
            calibration.level_reference,
        )
        self.distance = DistanceFilter(
            calibration.distance_min_mm,
            calibration.distance_max_mm,
            calibration.distance_max_jump_mm,
        )
        self.wrap = 1 << wrap_bits
        self._last_t_us: int | None = None

    def process(
        self,
        t_us: int,
        gyro_dps: ArrayLike,
        accel_ms2: ArrayLike,
        distance_mm: float,
        force_raw: ArrayLike,
    ) -> tuple[float, float, float, tuple[float | None, ...]]:
        dt = 0.0 if self._last_t_us is None else ((t_us - self._last_t_us) % self.wrap) * 1e-6
        self._last_t_us = t_us
        alpha, theta = self.tilt.update(gyro_dps, accel_ms2, dt)
        d = self.distance.update(distance_mm)
        length = (
            central_length_mm(d, alpha, self.calibration.distance_offset_mm)
            if math.isfinite(alpha) and alpha < 0.5 * math.pi
            else math.nan
        )
        forces = tuple(
            None if cal is None else float(cal.apply(raw))
            for cal, raw in zip(self.calibration.force, force_raw, strict=True)
        )
        return math.degrees(alpha), math.degrees(theta), length, forces
