"""Pose of the moving platform under constant curvature without torsion (section III-IV).

The centre line is a circular arc of length L and angle alpha in the vertical plane of
azimuth theta (the bending direction of :mod:`model.kinematics`); the fixed platform's
centre is the origin with z along the un-bent axis. The paper states the robot does not
twist (section IV-B), so the platform frame is carried along the arc by the rotation
about the bend's binormal ``n = (-sin theta, cos theta, 0)`` by alpha:

    Rot = Rz(theta) Ry(alpha) Rz(-theta)
        = cos(alpha) I + (1 - cos(alpha)) n n^T + sin(alpha) [n]_x,

    position = L * ((1 - cos alpha)/alpha * (cos theta, sin theta), sin(alpha)/alpha).

With this rotation the platform images of the three FAE attachment points lie at the
ends of concentric arcs of lengths L1, L2, L3 from eqs. (1)-(3) (tested). The limits at
alpha -> 0 use ``sinc`` so the straight pose is exact: position (0, 0, L), Rot = I.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from model import _checks


def pose_unchecked(
    theta: NDArray[np.float64], alpha: NDArray[np.float64], length: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """:func:`platform_pose` without input checks; shared with the chains."""
    half_sinc = np.sinc(alpha / (2.0 * np.pi))  # sin(alpha/2) / (alpha/2)
    # (1 - cos a)/a = sin(a/2) * sinc(a/2) and sin(a)/a = sinc(a): no 0/0 at a = 0.
    radial = length * np.sin(0.5 * alpha) * half_sinc
    ct, st = np.cos(theta), np.sin(theta)
    shape = np.broadcast_shapes(theta.shape, alpha.shape, length.shape)
    position = np.empty((*shape, 3))
    position[..., 0] = radial * ct
    position[..., 1] = radial * st
    position[..., 2] = length * np.sinc(alpha / np.pi)
    ca, sa = np.cos(alpha), np.sin(alpha)
    one_minus = 1.0 - ca
    rotation = np.empty((*shape, 3, 3))
    rotation[..., 0, 0] = ca + one_minus * st * st
    rotation[..., 0, 1] = -one_minus * st * ct
    rotation[..., 0, 2] = sa * ct
    rotation[..., 1, 0] = rotation[..., 0, 1]
    rotation[..., 1, 1] = ca + one_minus * ct * ct
    rotation[..., 1, 2] = sa * st
    rotation[..., 2, 0] = -sa * ct
    rotation[..., 2, 1] = -sa * st
    rotation[..., 2, 2] = ca
    return position, rotation


def platform_pose(
    theta_rad: ArrayLike, alpha_rad: ArrayLike, length_mm: ArrayLike
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Centre position (..., 3) in mm and rotation matrix (..., 3, 3) of the moving platform.

    Args:
        theta_rad: bending direction (rad).
        alpha_rad: bending angle (rad), >= 0.
        length_mm: central length L (mm), > 0.
    """
    theta = _checks.as_float_array("theta_rad", theta_rad)
    alpha = _checks.nonnegative("alpha_rad", alpha_rad)
    length = _checks.positive("length_mm", length_mm)
    return pose_unchecked(theta, alpha, length)


def attitude_from_position(
    position_mm: ArrayLike,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """(theta_rad, alpha_rad, length_mm) of the constant-curvature arc ending at a position.

    The inverse of :func:`platform_pose`'s position: ``theta = atan2(y, x)``,
    ``alpha = 2 atan2(rho, z)`` with ``rho = hypot(x, y)`` (the tangent-chord angle is
    alpha/2), and ``L = chord / sinc(alpha/2)``. On the axis (rho = 0) theta is 0.

    Args:
        position_mm: target platform centre (..., 3) in mm; must not be the origin.
    """
    position = _checks.triplets("position_mm", position_mm)
    x, y, z = position[..., 0], position[..., 1], position[..., 2]
    rho = np.hypot(x, y)
    chord = np.hypot(rho, z)
    behind = (rho == 0.0) & (z <= 0.0)
    if behind.any():
        bad = position[behind][0]
        raise ValueError(
            f"position_mm = {tuple(float(v) for v in bad)} is not allowed: no arc of angle "
            "< 360 deg ends on the axis at z <= 0; need x, y != 0 or z > 0"
        )
    alpha = 2.0 * np.arctan2(rho, z)
    theta = np.where(rho > 0.0, np.arctan2(y, x), 0.0)
    return theta, alpha, chord / np.sinc(alpha / (2.0 * np.pi))
