"""Kinematics of the parallel soft robot: FAE lengths <-> attitude, eqs. (1)-(3) and (5).

Eqs. (1)-(3) (section III) give the three FAE centre-line lengths of a constant-curvature
bend with bending direction ``theta``, bending angle ``alpha`` and central length ``L``:

    L_i = L - R * alpha * cos(theta + phi_i),  phi_3 = 0, phi_2 = 2 pi/3, phi_1 = 4 pi/3.

Geometric reading used throughout pasoro: FAE ``i`` sits at azimuth ``psi_i = 2 pi i / 3``
on the circle of radius R (FAE 3 on +x, FAE 1 at 120 deg, FAE 2 at 240 deg) and ``theta``
is the azimuth of the centre of curvature, i.e. the direction the platform bends to. Then
``cos(psi_i - theta) = cos(theta + phi_i)``: the FAE nearest ``theta`` is the shortest
(inside of the bend), the one opposite the longest.

Inverse (derived here, it is not the printed eq. (5)): with ``sum_i cos(theta + phi_i) = 0``

    L = (L1 + L2 + L3) / 3,
    R alpha cos(theta) = (L1 + L2 - 2 L3) / 3,   R alpha sin(theta) = (L2 - L1) / sqrt(3),

so ``theta = atan2(sqrt(3) (L2 - L1), L1 + L2 - 2 L3)`` and
``alpha = sqrt(2 [(L1-L2)^2 + (L2-L3)^2 + (L3-L1)^2]) / (3 R)`` (the printed alpha and L
of eq. (5) are right; its theta is not, see :func:`attitude_from_lengths_paper_eq5`).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from model import _checks

#: Phase of each FAE in eqs. (1)-(3), index 0 = FAE 1: (4 pi/3, 2 pi/3, 0).
PHASES_RAD = np.array([4.0 * math.pi / 3.0, 2.0 * math.pi / 3.0, 0.0])
#: Azimuth of each FAE's centre on the platform circle (FAE 1, 2, 3) consistent with eqs. (1)-(3).
AZIMUTHS_RAD = np.array([2.0 * math.pi / 3.0, 4.0 * math.pi / 3.0, 0.0])

#: theta is reported undefined where ``R * alpha`` is below this fraction of the largest length
#: (length differences that small are round-off, not a bend).
THETA_UNDEFINED_RELATIVE = 1e-12

_SQRT3 = math.sqrt(3.0)


class Attitude(NamedTuple):
    """Attitude of the moving platform (arrays of the batch shape).

    theta_rad: bending direction (azimuth of the centre of curvature), in (-pi, pi];
        0 where ``theta_defined`` is False.
    alpha_rad: bending angle >= 0.
    length_mm: central (centre-line) length L.
    theta_defined: False where alpha is (numerically) zero and theta has no meaning.
    """

    theta_rad: NDArray[np.float64]
    alpha_rad: NDArray[np.float64]
    length_mm: NDArray[np.float64]
    theta_defined: NDArray[np.bool_]


def lengths_from_attitude(
    theta_rad: ArrayLike, alpha_rad: ArrayLike, length_mm: ArrayLike, radius_mm: ArrayLike
) -> NDArray[np.float64]:
    """FAE lengths (L1, L2, L3) in mm, shape (..., 3), from eqs. (1)-(3).

    Args:
        theta_rad: bending direction (rad), any real.
        alpha_rad: bending angle (rad), >= 0.
        length_mm: central length L (mm), > 0.
        radius_mm: R, radius of the FAE circle (mm), > 0.

    Lengths are not checked for positivity: a very sharp bend can give L_i <= 0, which the
    chains report as infeasible.
    """
    theta = _checks.as_float_array("theta_rad", theta_rad)
    alpha = _checks.nonnegative("alpha_rad", alpha_rad)
    length = _checks.positive("length_mm", length_mm)
    radius = _checks.positive("radius_mm", radius_mm)
    r_alpha = (radius * alpha)[..., None]
    return length[..., None] - r_alpha * np.cos(theta[..., None] + PHASES_RAD)


def shortest_fae_shortening_mm(
    theta_rad: NDArray[np.float64], alpha_rad: NDArray[np.float64], radius_mm: ArrayLike
) -> NDArray[np.float64]:
    """``L - min_i L_i = R alpha max_i cos(theta + phi_i)`` in mm, from eqs. (1)-(3).

    How much shorter than the central length the shortest FAE is: every FAE length is
    positive exactly when ``L`` exceeds this. Unchecked (callers validate their inputs).
    """
    reach = np.cos(np.asarray(theta_rad)[..., None] + PHASES_RAD).max(axis=-1)
    return np.asarray(radius_mm, dtype=float) * np.asarray(alpha_rad) * reach


def attitude_unchecked(lengths: NDArray[np.float64], radius: NDArray[np.float64]) -> Attitude:
    """:func:`attitude_from_lengths` without input checks (for callers that checked)."""
    l1, l2, l3 = lengths[..., 0], lengths[..., 1], lengths[..., 2]
    along = (l1 + l2 - 2.0 * l3) / 3.0  # R alpha cos(theta)
    across = (l2 - l1) / _SQRT3  # R alpha sin(theta)
    r_alpha = np.hypot(along, across)
    alpha = r_alpha / radius
    scale = np.maximum(np.abs(lengths).max(axis=-1), 1.0)
    defined = r_alpha > THETA_UNDEFINED_RELATIVE * scale
    theta = np.where(defined, np.arctan2(across, along), 0.0)
    return Attitude(theta, alpha, (l1 + l2 + l3) / 3.0, defined)


def attitude_from_lengths(lengths_mm: ArrayLike, radius_mm: ArrayLike) -> Attitude:
    """Attitude (theta, alpha, L) from FAE lengths (..., 3): the exact inverse of eqs. (1)-(3).

    Where alpha is zero (all lengths equal to round-off) theta is returned as 0 and
    ``theta_defined`` is False; no NaN and no division by zero.
    """
    lengths = _checks.triplets("lengths_mm", lengths_mm)
    lengths = _checks.positive("lengths_mm", lengths)
    radius = _checks.positive("radius_mm", radius_mm)
    return attitude_unchecked(lengths, radius)


def attitude_from_lengths_paper_eq5(
    elongations_mm: ArrayLike, radius_mm: ArrayLike
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """The paper's printed eq. (5), verbatim, for the test that shows its inconsistency.

    ``theta = atan2(sqrt(3) (dL2 - dL3), dL2 + dL3 - dL1)``, ``alpha`` and ``L`` as printed
    (``L`` is the mean of the arguments). The printed theta does not invert eqs. (1)-(3):
    its second argument ``dL2 + dL3 - dL1`` is not even invariant to adding the same
    elongation to all three FAEs (which cannot change the bending direction), and for
    lengths from eqs. (1)-(3) with theta = 0, alpha = 0.5, L = 100, R = 38 it returns
    83 deg instead of 0. Not used by the chains.

    Returns:
        (theta_rad, alpha_rad, length_mm) as printed.
    """
    d = _checks.triplets("elongations_mm", elongations_mm)
    radius = _checks.positive("radius_mm", radius_mm)
    d1, d2, d3 = d[..., 0], d[..., 1], d[..., 2]
    theta = np.arctan2(_SQRT3 * (d2 - d3), d2 + d3 - d1)
    alpha = np.sqrt(2.0 * ((d1 - d2) ** 2 + (d2 - d3) ** 2 + (d3 - d1) ** 2)) / (3.0 * radius)
    return theta, alpha, (d1 + d2 + d3) / 3.0
