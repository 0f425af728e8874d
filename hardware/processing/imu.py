"""Gyro bias, levelling and the complementary tilt filter for the moving platform's IMU.

Relation to the paper's constant-curvature model (section III, ``model.pose``): the platform
frame is the base frame rotated by ``Rot = Rz(theta) Ry(alpha) Rz(-theta)``, i.e. the
platform normal is tilted by alpha toward the azimuth theta. With the base level (robot
pointing up), an accelerometer at rest on the platform measures the specific force
``g * Rot^T e_z``, whose direction in the platform frame is

    u = (-sin(alpha) cos(theta), -sin(alpha) sin(theta), cos(alpha)),

so ``alpha = atan2(hypot(ux, uy), uz)`` and ``theta = atan2(-uy, -ux)``
(:func:`tilt_from_gravity`). The accelerometer cannot see a rotation about gravity, which the
no-torsion assumption of the paper rules out anyway.

The complementary filter propagates ``u`` with the bias-corrected gyro rate (a world-fixed
vector seen in the body frame obeys ``du/dt = -omega x u``) and then moves it a fraction
``k = dt / (tau + dt)`` of the way (along the great circle, i.e. by slerp) toward the
measured accelerometer direction. For rotation about one axis this is exactly the linear
discrete complementary filter ``angle = (1-k)(angle + omega dt) + k angle_acc`` whose step
response error decays as ``(1-k)^n`` and whose steady-state error for a gyro bias ``b``
is ``b * tau`` (tested against these closed forms).

Start-up: the first accelerometer reading alone would start ``u`` with that sample's noise,
which then decays only as ``(1-k)^n``: 0.55 of it remains after 0.3 s with tau = 0.5 s. So
the n-th usable reading after the start gets the weight ``max(k, 1/n)`` instead (a growing
memory): ``u`` is the mean of the gyro-propagated readings until the filter's own memory,
``(tau + dt) / dt`` readings, is reached, and its error falls as ``1/sqrt(n)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

STANDARD_GRAVITY_MS2 = 9.80665


@dataclass(frozen=True)
class GyroBias:
    """Mean gyro rate at rest (deg/s) per axis, with the spread and sample count used."""

    bias_dps: tuple[float, float, float]
    std_dps: tuple[float, float, float]
    n_samples: int


def estimate_gyro_bias(
    gyro_dps: ArrayLike, max_std_dps: float = 2.0, min_samples: int = 20
) -> GyroBias:
    """Bias of a gyro at rest: the per-axis mean of ``gyro_dps`` (N, 3) in deg/s.

    Refuses data that do not look like rest (any axis spread above ``max_std_dps``), since a
    bias taken while the platform moves would be wrong by the motion's mean rate.
    """
    g = np.asarray(gyro_dps, dtype=float)
    if g.ndim != 2 or g.shape[1] != 3:
        raise ValueError(f"gyro_dps shape = {g.shape} is not allowed: need (N, 3)")
    if g.shape[0] < min_samples:
        raise ValueError(
            f"gyro_dps samples = {g.shape[0]} is not allowed: need >= {min_samples} at rest"
        )
    if not np.isfinite(g).all():
        raise ValueError("gyro_dps contains non-finite values: not allowed")
    std = g.std(axis=0, ddof=1)
    if (std > max_std_dps).any():
        raise ValueError(
            f"gyro_dps spread = {np.round(std, 3).tolist()} deg/s is not allowed: the platform"
            f" must be at rest (spread <= {max_std_dps} deg/s per axis)"
        )
    mean = g.mean(axis=0)
    return GyroBias(tuple(map(float, mean)), tuple(map(float, std)), int(g.shape[0]))


def gravity_direction(accel_ms2: ArrayLike) -> NDArray[np.float64]:
    """Unit vector of the mean specific force of accelerometer data (N, 3) or (3,)."""
    a = np.asarray(accel_ms2, dtype=float)
    mean = a.reshape(-1, 3).mean(axis=0)
    norm = float(np.linalg.norm(mean))
    if not math.isfinite(norm) or norm < 0.1 * STANDARD_GRAVITY_MS2:
        raise ValueError(
            f"accel_ms2 magnitude = {norm:.3g} m/s^2 is not allowed: need about 9.81 (at rest)"
        )
    return mean / norm


def tilt_from_gravity(u: ArrayLike) -> tuple[float, float]:
    """(alpha_rad, theta_rad) from the body-frame gravity direction (see module docstring).

    Straight up (alpha = 0) theta is undefined; 0 is returned.
    """
    ux, uy, uz = float(u[0]), float(u[1]), float(u[2])
    horizontal = math.hypot(ux, uy)
    alpha = math.atan2(horizontal, uz)
    theta = math.atan2(-uy, -ux) if horizontal > 1e-12 else 0.0
    return alpha, theta


def rotation_aligning(a: ArrayLike, b: ArrayLike) -> NDArray[np.float64]:
    """The smallest rotation matrix taking unit vector ``a`` onto unit vector ``b``."""
    a = np.asarray(a, float) / np.linalg.norm(a)
    b = np.asarray(b, float) / np.linalg.norm(b)
    v = np.cross(a, b)
    c = float(np.dot(a, b))
    if c < -1.0 + 1e-12:
        raise ValueError("level reference points downward: mount upside down is not supported")
    vx = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
    return np.eye(3) + vx + vx @ vx / (1.0 + c)


# The per-sample maths runs at up to 1 kHz on 3-vectors: plain floats are ~20x faster than
# numpy calls of this size (measured: 105 -> 10 us per filter update on the dev box).
Vec = tuple[float, float, float]


def _dot(a: Vec, b: Vec) -> float:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _cross(a: Vec, b: Vec) -> Vec:
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def _unit(a: Vec) -> Vec:
    n = math.sqrt(_dot(a, a))
    return (a[0] / n, a[1] / n, a[2] / n)


def _rotate(u: Vec, rotvec: Vec) -> Vec:
    """Rodrigues rotation of ``u`` by the rotation vector ``rotvec`` (rad)."""
    angle = math.sqrt(_dot(rotvec, rotvec))
    if angle < 1e-15:
        return u
    k = (rotvec[0] / angle, rotvec[1] / angle, rotvec[2] / angle)
    c, s = math.cos(angle), math.sin(angle)
    kxu = _cross(k, u)
    ku = _dot(k, u) * (1.0 - c)
    return (u[0] * c + kxu[0] * s + k[0] * ku, u[1] * c + kxu[1] * s + k[1] * ku,
            u[2] * c + kxu[2] * s + k[2] * ku)


def _slerp(a: Vec, b: Vec, k: float) -> Vec:
    """Point a fraction ``k`` of the great-circle way from unit ``a`` to unit ``b``."""
    c = min(1.0, max(-1.0, _dot(a, b)))
    omega = math.acos(c)
    if omega < 1e-9:
        out = (a[0] + k * (b[0] - a[0]), a[1] + k * (b[1] - a[1]), a[2] + k * (b[2] - a[2]))
    else:
        s = math.sin(omega)
        wa, wb = math.sin((1 - k) * omega) / s, math.sin(k * omega) / s
        out = (wa * a[0] + wb * b[0], wa * a[1] + wb * b[1], wa * a[2] + wb * b[2])
    return _unit(out)


def _apply(m: tuple[Vec, Vec, Vec], v) -> Vec:
    x, y, z = float(v[0]), float(v[1]), float(v[2])
    return (m[0][0] * x + m[0][1] * y + m[0][2] * z, m[1][0] * x + m[1][1] * y + m[1][2] * z,
            m[2][0] * x + m[2][1] * y + m[2][2] * z)


class TiltFilter:
    """Complementary filter of gyro (deg/s) and accelerometer (m/s^2) for the platform tilt.

    Args:
        time_constant_s: tau; the accelerometer's weight per step is ``dt / (tau + dt)``.
        gyro_bias_dps: subtracted from every gyro reading (from :func:`estimate_gyro_bias`).
        level_reference: accelerometer direction measured with the robot straight (alpha = 0);
            corrects a tilted sensor mount. ``None``: the sensor z axis is the platform normal.
        accel_gate: accelerometer readings whose magnitude differs from g by more than this
            fraction are not used for correction (shocks, dynamics), only the gyro.
    """

    def __init__(
        self,
        time_constant_s: float = 0.5,
        gyro_bias_dps: ArrayLike = (0.0, 0.0, 0.0),
        level_reference: ArrayLike | None = None,
        accel_gate: float = 0.2,
    ) -> None:
        if not (math.isfinite(time_constant_s) and time_constant_s > 0):
            raise ValueError(f"time_constant_s = {time_constant_s} is not allowed: need > 0 s")
        self.tau = float(time_constant_s)
        bias = np.radians(np.asarray(gyro_bias_dps, dtype=float).reshape(3))
        self.bias_rad: Vec = (float(bias[0]), float(bias[1]), float(bias[2]))
        mount = (
            np.eye(3)
            if level_reference is None
            else rotation_aligning(level_reference, (0.0, 0.0, 1.0))
        )
        self.mount = tuple(tuple(float(v) for v in row) for row in mount)
        self.accel_gate = accel_gate
        self.u: Vec | None = None
        self.readings = 0  # usable accelerometer readings since the start (growing memory)

    def reset(self) -> None:
        self.u = None
        self.readings = 0

    def update(self, gyro_dps: ArrayLike, accel_ms2: ArrayLike, dt_s: float) -> tuple[float, float]:
        """Advance by ``dt_s`` seconds; return (alpha_rad, theta_rad)."""
        b = self.bias_rad
        omega = _apply(self.mount, (math.radians(gyro_dps[0]) - b[0],
                                    math.radians(gyro_dps[1]) - b[1],
                                    math.radians(gyro_dps[2]) - b[2]))
        accel = _apply(self.mount, accel_ms2)
        norm = math.sqrt(_dot(accel, accel))
        usable = math.isfinite(norm) and (
            abs(norm / STANDARD_GRAVITY_MS2 - 1.0) <= self.accel_gate
        )
        measured = (accel[0] / norm, accel[1] / norm, accel[2] / norm) if usable else None
        if self.u is None:
            if measured is None:
                return math.nan, math.nan
            self.u = measured
            self.readings = 1
            return tilt_from_gravity(self.u)
        if dt_s > 0 and all(math.isfinite(w) for w in omega):
            self.u = _rotate(self.u, (-omega[0] * dt_s, -omega[1] * dt_s, -omega[2] * dt_s))
        if measured is not None and dt_s > 0:
            self.readings += 1
            weight = max(dt_s / (self.tau + dt_s), 1.0 / self.readings)
            self.u = _slerp(self.u, measured, weight)
        return tilt_from_gravity(self.u)
