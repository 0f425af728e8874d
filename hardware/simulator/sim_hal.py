"""The firmware's HAL on a simulated rig: pneumatics, platform response, sensors, UART buffers.

Time comes from a clock object (``VirtualClock`` in tests, ``MonotonicClock`` when serving);
``ticks_us`` wraps at ``ticks_period`` like MicroPython's. The plant is advanced lazily
(exactly, see ``pneumatics``) whenever the firmware touches it. The platform follows the
quasi-static response of the true pressures through a first-order lag (``tau_platform_s``);
its rotation comes from ``model.pose.platform_pose``, the gyro sees the body rate between
two platform updates, the accelerometer the tilted gravity. The platform is updated at most
every ``PLATFORM_PERIOD_S`` (5 ms, a sixth of its 30 ms lag): the model and the pose cost
about 0.3 ms each time, and at 1 kHz every sample would otherwise pay it, which a loaded
2-core machine cannot afford in real time. Sensor failures and a stuck
valve can be injected (``fail_sensor``, ``stick_valve``).
"""

from __future__ import annotations

import math
import time

import numpy as np

from hardware.firmware.hal import TICKS_PERIOD, Hal
from hardware.simulator.pneumatics import PneumaticChannel
from hardware.simulator.sensors import (
    ForceSensor,
    Imu,
    PressureSensor,
    Ultrasonic,
    beam_distance_mm,
)

#: Shortest interval between two platform updates, s.
PLATFORM_PERIOD_S = 0.005

SENSOR_NAMES = ("pressure0", "pressure1", "pressure2", "distance", "imu", "force0", "force1",
                "force2")


class SimHal(Hal):
    """Simulated hardware. ``response`` has ``evaluate(pressures_kpa) -> Response``."""

    def __init__(
        self,
        clock,
        response,
        seed: int = 0,
        full_scale_kpa: float = 100.0,
        tau_valve_s: float = 0.05,
        tau_vent_s: float = 0.02,
        tau_platform_s: float = 0.03,
        valve_gains: tuple[float, float, float] | None = None,
        pressure_noise_kpa: float = 0.1,
        distance_dropout: float = 0.02,
        ticks_period: int = TICKS_PERIOD,
    ) -> None:
        from model.pose import platform_pose

        self._pose = platform_pose
        self.clock = clock
        self.response = response
        self.ticks_period = ticks_period
        rng = np.random.default_rng(seed)
        gains = valve_gains if valve_gains is not None else tuple(rng.uniform(0.95, 1.0, 3))
        self.channels = [
            PneumaticChannel(tau_valve_s, tau_vent_s, full_scale_kpa, float(g)) for g in gains
        ]
        self.pressure_sensors = [PressureSensor(rng, pressure_noise_kpa) for _ in range(3)]
        self.ultrasonic = Ultrasonic(rng, dropout=distance_dropout)
        self.imu = Imu(rng)
        self.force_sensors = [ForceSensor(rng) for _ in range(3)]
        self.tau_platform_s = tau_platform_s
        self.rx = bytearray()  # host -> device bytes of source 0 not yet read by the firmware
        self.rx_sources: dict[int, bytearray] = {}  # the same for other sources (pty, TCP)
        self.tx = bytearray()  # device -> host bytes when no sink is set
        self.tx_sink = None  # callable(bytes, to) taking every frame; to = source or None
        self.vent_log: list[tuple[int, int, bool]] = []  # (clock us, channel, opened)
        self._last_us = clock.now_us()
        first = response.evaluate((0.0, 0.0, 0.0))
        self._state = np.array(
            [
                first.alpha_rad * math.cos(first.theta_rad),
                first.alpha_rad * math.sin(first.theta_rad),
                first.length_mm,
                *first.forces_n,
            ]
        )
        self._platform_us = self._last_us
        self._rotation, self._z_mm = self._pose_of(self._state)
        self._rate_rad_s = np.zeros(3)

    # --- plant ----------------------------------------------------------------------------
    def _sync(self) -> int:
        now = self.clock.now_us()
        dt_s = (now - self._last_us) / 1e6
        if dt_s > 0:
            for channel in self.channels:
                channel.advance(dt_s)
            self._last_us = now
        return now

    def true_pressures_kpa(self) -> tuple[float, float, float]:
        self._sync()
        return tuple(c.pressure_kpa for c in self.channels)

    def _pose_of(self, state: np.ndarray):
        alpha = math.hypot(state[0], state[1])
        theta = math.atan2(state[1], state[0]) if alpha > 0 else 0.0
        position, rotation = self._pose(theta, alpha, state[2])
        return np.asarray(rotation), float(np.asarray(position)[2])

    def _update_platform(self) -> None:
        now = self._sync()
        dt_s = (now - self._platform_us) / 1e6
        if dt_s < PLATFORM_PERIOD_S:
            return
        r = self.response.evaluate(self.true_pressures_kpa())
        target = np.array(
            [r.alpha_rad * math.cos(r.theta_rad), r.alpha_rad * math.sin(r.theta_rad),
             r.length_mm, *r.forces_n]
        )
        self._state = target + (self._state - target) * math.exp(-dt_s / self.tau_platform_s)
        rotation, self._z_mm = self._pose_of(self._state)
        # Body rate from R_old^T R_new = I + [w dt]x for small steps.
        delta = self._rotation.T @ rotation
        skew = 0.5 * (delta - delta.T)
        self._rate_rad_s = np.array([skew[2, 1], skew[0, 2], skew[1, 0]]) / dt_s
        self._rotation = rotation
        self._platform_us = now

    def platform_state(self) -> dict:
        """True (lagged) platform attitude, for tests and logs (rad, mm, N)."""
        self._update_platform()
        alpha = math.hypot(self._state[0], self._state[1])
        return {
            "alpha_rad": alpha,
            "theta_rad": math.atan2(self._state[1], self._state[0]) if alpha > 0 else 0.0,
            "length_mm": float(self._state[2]),
            "forces_n": tuple(float(f) for f in self._state[3:]),
            "beam_mm": beam_distance_mm(float(self._state[2]), alpha, self._z_mm),
        }

    # --- fault injection ------------------------------------------------------------------
    def fail_sensor(self, name: str) -> None:
        """Make sensor ``name`` (one of SENSOR_NAMES) return nothing from now on."""
        if name not in SENSOR_NAMES:
            raise ValueError(f"sensor = {name!r} is not allowed: one of {list(SENSOR_NAMES)}")
        if name.startswith("pressure"):
            self.pressure_sensors[int(name[-1])].failed = True
        elif name.startswith("force"):
            self.force_sensors[int(name[-1])].failed = True
        elif name == "distance":
            self.ultrasonic.failed = True
        else:
            self.imu.failed = True

    def stick_valve(self, ch: int, stuck: bool = True) -> None:
        """Channel ``ch``'s regulator delivers full scale whatever its command."""
        self._sync()
        self.channels[ch].stuck_open = stuck

    # --- HAL ------------------------------------------------------------------------------
    def ticks_us(self):
        return self.clock.now_us() % self.ticks_period

    def read_pressure_kpa(self, ch):
        self._sync()
        return self.pressure_sensors[ch].read(self.channels[ch].pressure_kpa)

    def set_valve(self, ch, duty):
        self._sync()
        self.channels[ch].duty = duty

    def vent(self, ch, opened=True):
        now = self._sync()
        self.channels[ch].vent_open = bool(opened)
        self.vent_log.append((now, ch, bool(opened)))
        if len(self.vent_log) > 10000:
            del self.vent_log[:5000]

    def read_distance_mm(self):
        self._update_platform()
        alpha = math.hypot(self._state[0], self._state[1])
        beam = beam_distance_mm(float(self._state[2]), alpha, self._z_mm)
        return self.ultrasonic.read(self._platform_us / 1e6, beam)

    def read_imu(self):
        self._update_platform()
        return self.imu.read(self._rotation, self._rate_rad_s)

    def read_force_raw(self, i):
        self._update_platform()
        return self.force_sensors[i].read(float(self._state[3 + i]))

    def uart_read(self):
        if not self.rx:
            return b""
        data = bytes(self.rx)
        self.rx = bytearray()
        return data

    def feed(self, source: int, data: bytes) -> None:
        """Bytes from the host on ``source`` (the server's endpoints have their own ids)."""
        self.rx_sources.setdefault(source, bytearray()).extend(data)

    def uart_read_all(self):
        out = [(0, self.uart_read())]
        for source, buf in self.rx_sources.items():
            if buf:
                out.append((source, bytes(buf)))
                buf.clear()
        return out

    def uart_write(self, data):
        self.uart_reply(data, None)

    def uart_reply(self, data, source):
        if self.tx_sink is not None:
            self.tx_sink(bytes(data), source)
        else:
            self.tx.extend(data)

    def wait_us(self, timeout_us):
        if hasattr(self.clock, "advance_us"):
            self.clock.advance_us(max(int(timeout_us), 1))
        else:
            time.sleep(timeout_us / 1e6)
