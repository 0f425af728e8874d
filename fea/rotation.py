"""Finite rotations: rotation vectors, the exponential map, axis-angle and the tilt convention.

A rotation vector phi (rad) stands for R = exp([phi]x) (Rodrigues). The left Jacobian J_l
maps an increment of phi to the spatial rotation increment: dR R^T = [J_l(phi) dphi]x.

The tilt convention is the paper model's (model/pose.py, reimplemented here because fea
imports nothing of ours): R = Rz(theta) Ry(alpha) Rz(-theta), a rotation by alpha about
n = (-sin theta, cos theta, 0). For any R, alpha is the angle of the body's z axis R e_z
from the global z axis and theta the azimuth of that axis' tilt.
"""

from __future__ import annotations

import numpy as np

#: below this angle (rad) the series forms are used: exp_map / log_map's 0/0 limits
_SMALL = 1e-6
#: below this angle (a - sin a)/a^3 is summed as its series (the direct form cancels)
_SERIES = 0.05


def skew(v: np.ndarray) -> np.ndarray:
    """[v]x with [v]x w = v x w; v of shape (..., 3) -> (..., 3, 3)."""
    v = np.asarray(v, dtype=float)
    out = np.zeros((*v.shape[:-1], 3, 3))
    out[..., 0, 1], out[..., 0, 2] = -v[..., 2], v[..., 1]
    out[..., 1, 0], out[..., 1, 2] = v[..., 2], -v[..., 0]
    out[..., 2, 0], out[..., 2, 1] = -v[..., 1], v[..., 0]
    return out


def _ratios(angle: float) -> tuple[float, float, float]:
    """sin(a)/a, (1 - cos a)/a^2, (a - sin a)/a^3 to round-off for every a >= 0 (the direct
    forms of the last two lose ~eps/a^2 to cancellation: 1e-4 at a = 1e-6)."""
    half = 0.5 * angle
    sinc = np.sinc(angle / np.pi)
    b = 0.5 * float(np.sinc(half / np.pi)) ** 2  # 2 sin^2(a/2) / a^2
    if angle < _SERIES:
        a2 = angle * angle
        c = 1.0 / 6.0 - a2 / 120.0 + a2 * a2 / 5040.0 - a2 * a2 * a2 / 362880.0
    else:
        c = (angle - np.sin(angle)) / angle**3
    return float(sinc), b, float(c)


def exp_map(phi: np.ndarray) -> np.ndarray:
    """R = exp([phi]x) for a rotation vector phi (rad), shape (3,) -> (3, 3)."""
    phi = np.asarray(phi, dtype=float)
    a, b, _ = _ratios(float(np.linalg.norm(phi)))
    K = skew(phi)
    return np.eye(3) + a * K + b * (K @ K)


def left_jacobian(phi: np.ndarray) -> np.ndarray:
    """J_l(phi) = I + (1 - cos a)/a^2 [phi]x + (a - sin a)/a^3 [phi]x^2 (a = |phi|)."""
    phi = np.asarray(phi, dtype=float)
    _, b, c = _ratios(float(np.linalg.norm(phi)))
    K = skew(phi)
    return np.eye(3) + b * K + c * (K @ K)


def log_map(R: np.ndarray) -> np.ndarray:
    """The rotation vector phi (rad, |phi| <= pi) with exp([phi]x) = R."""
    R = np.asarray(R, dtype=float)
    cos_a = float(np.clip(0.5 * (np.trace(R) - 1.0), -1.0, 1.0))
    angle = float(np.arccos(cos_a))
    w = 0.5 * np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    if angle < _SMALL:
        return w  # sin(a) ~ a
    if np.pi - angle > 1e-4:
        return w * (angle / np.sin(angle))
    # near pi: axis from the symmetric part, R + I = 2 n n^T (+ O(pi - a)); sign from w
    B = 0.5 * (R + np.eye(3))
    k = int(np.argmax(np.diag(B)))
    n = B[:, k] / np.sqrt(max(B[k, k], 1e-300))
    if n @ w < 0.0:
        n = -n
    return n / np.linalg.norm(n) * angle


def axis_angle(R: np.ndarray) -> tuple[np.ndarray, float]:
    """(unit axis, angle in rad in [0, pi]); the axis is (0, 0, 1) for the identity."""
    phi = log_map(R)
    angle = float(np.linalg.norm(phi))
    if angle == 0.0:
        return np.array([0.0, 0.0, 1.0]), 0.0
    return phi / angle, angle


def tilt_rotation(alpha: float, theta: float) -> np.ndarray:
    """R = Rz(theta) Ry(alpha) Rz(-theta) (rad): tilt by alpha towards azimuth theta."""
    axis = np.array([-np.sin(theta), np.cos(theta), 0.0])
    return exp_map(alpha * axis)


def tilt_angles(R: np.ndarray) -> tuple[float, float]:
    """(alpha, theta) in rad: alpha = angle of R e_z from e_z in [0, pi], theta = its
    azimuth atan2 in (-pi, pi] (0 when alpha = 0)."""
    z = np.asarray(R, dtype=float)[:, 2]
    alpha = float(np.arctan2(np.hypot(z[0], z[1]), z[2]))
    theta = float(np.arctan2(z[1], z[0])) if np.hypot(z[0], z[1]) > 1e-15 else 0.0
    return alpha, theta
