"""Sensor models of the simulated rig (seeded ``numpy.random.Generator`` for every noise).

- pressure sensor: true pressure + white noise (kPa);
- ultrasonic: a new measurement every ``period_s`` (50 Hz), white noise then quantised to a
  3 mm resolution, each measurement lost (no echo -> None) with probability ``dropout``;
- IMU: gyro = body angular rate + constant bias + white noise (deg/s); accelerometer =
  specific force ``g R^T e_z`` at quasi-static motion + bias + white noise (m/s^2);
- thin-film force sensor: a play (backlash) operator of half-width ``hysteresis_n`` for the
  loading/unloading hysteresis, then the saturating FSR-like curve
  ``raw = full_scale * F / (F + f_half_n)`` + noise, rounded and clipped to 12 bits.

A failed sensor (fault injection) returns None for good.
"""

from __future__ import annotations

import math

import numpy as np

STANDARD_GRAVITY_MS2 = 9.80665


class PressureSensor:
    def __init__(self, rng: np.random.Generator, noise_kpa: float = 0.1) -> None:
        self.rng = rng
        self.noise_kpa = noise_kpa
        self.failed = False

    def read(self, true_kpa: float) -> float | None:
        if self.failed:
            return None
        return true_kpa + self.noise_kpa * float(self.rng.standard_normal())


class Ultrasonic:
    def __init__(
        self,
        rng: np.random.Generator,
        resolution_mm: float = 3.0,
        noise_mm: float = 0.5,
        dropout: float = 0.02,
        period_s: float = 0.02,
    ) -> None:
        self.rng = rng
        self.resolution_mm = resolution_mm
        self.noise_mm = noise_mm
        self.dropout = dropout
        self.period_s = period_s
        self.failed = False
        self._next_s = 0.0
        self._value: float | None = None

    def read(self, t_s: float, true_mm: float) -> float | None:
        if self.failed:
            return None
        if t_s >= self._next_s:
            self._next_s = t_s + self.period_s
            if self.rng.random() < self.dropout:
                self._value = None
            else:
                noisy = true_mm + self.noise_mm * float(self.rng.standard_normal())
                self._value = self.resolution_mm * round(noisy / self.resolution_mm)
        return self._value


class Imu:
    def __init__(
        self,
        rng: np.random.Generator,
        gyro_bias_dps: tuple[float, float, float] | None = None,
        gyro_noise_dps: float = 0.05,
        accel_bias_mps2: tuple[float, float, float] | None = None,
        accel_noise_mps2: float = 0.02,
    ) -> None:
        self.rng = rng
        self.gyro_bias_dps = np.asarray(
            gyro_bias_dps if gyro_bias_dps is not None else rng.uniform(-0.5, 0.5, 3), float
        )
        self.accel_bias_mps2 = np.asarray(
            accel_bias_mps2 if accel_bias_mps2 is not None else rng.uniform(-0.05, 0.05, 3),
            float,
        )
        self.gyro_noise_dps = gyro_noise_dps
        self.accel_noise_mps2 = accel_noise_mps2
        self.failed = False

    def read(self, rotation: np.ndarray, rate_body_rad_s: np.ndarray):
        if self.failed:
            return None
        # plain floats: numpy's per-call overhead on 3-vectors dominated the simulator at 1 kHz
        noise = self.rng.standard_normal(6).tolist()
        rate = rate_body_rad_s.tolist()
        row = rotation[2, :].tolist()  # R^T e_z: third row of R
        gb, ab = self.gyro_bias_dps.tolist(), self.accel_bias_mps2.tolist()
        gyro = tuple(math.degrees(rate[i]) + gb[i] + self.gyro_noise_dps * noise[i]
                     for i in range(3))
        accel = tuple(STANDARD_GRAVITY_MS2 * row[i] + ab[i] + self.accel_noise_mps2 * noise[3 + i]
                      for i in range(3))
        return gyro, accel


class ForceSensor:
    def __init__(
        self,
        rng: np.random.Generator,
        f_half_n: float = 5.0,
        hysteresis_n: float = 0.1,
        full_scale: int = 4095,
        noise_counts: float = 2.0,
    ) -> None:
        self.rng = rng
        self.f_half_n = f_half_n
        self.hysteresis_n = hysteresis_n
        self.full_scale = full_scale
        self.noise_counts = noise_counts
        self.failed = False
        self._play_n = 0.0

    def effective_load_n(self, load_n: float) -> float:
        """Play operator: the output follows the load only once it moved by the half-width."""
        h = self.hysteresis_n
        self._play_n = min(max(self._play_n, load_n - h), load_n + h)
        return max(self._play_n, 0.0)

    def expected_raw(self, load_n: float) -> float:
        """Noise-free counts of a steady load (N): the sensor's law, which a calibration with
        known loads samples."""
        f = max(float(load_n), 0.0)
        return self.full_scale * f / (f + self.f_half_n)

    def read(self, load_n: float) -> int | None:
        if self.failed:
            return None
        raw = self.expected_raw(self.effective_load_n(load_n))
        raw += self.noise_counts * float(self.rng.standard_normal())
        return int(min(max(round(raw), 0), self.full_scale))


def beam_distance_mm(length_mm: float, alpha_rad: float, z_mm: float | None = None) -> float:
    """Ultrasonic beam length from the platform centre along its inward normal to the base.

    The same geometry as ``hardware.processing.distance``: centre height
    ``h = L sin(alpha)/alpha`` (or ``z_mm`` if given), beam ``d = h / cos(alpha)``.
    """
    h = z_mm if z_mm is not None else length_mm * float(np.sinc(alpha_rad / math.pi))
    return h / math.cos(alpha_rad)
