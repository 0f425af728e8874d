"""Statics of one FAE and of the platform, paper section IV, eqs. (6)-(26).

Units: forces N, moments N*mm, lengths mm, pressures MPa (= N/mm^2; callers at the CLI
edge convert from kPa), angles rad.

Documented readings of the printed equations (each has a test):

- Eq. (19) sums ``2 beta_n`` for ``n = 1..m`` while the product (18) runs over
  ``A_0 .. A_{m-1}``; the closed form here uses ``beta_0 .. beta_{m-1}`` (index shift) and
  gives the entries ``B_m, C_m`` the paper leaves unnamed:
  ``B_m = sum_k x_k cos(beta_k + Phi_k)``, ``C_m = -sum_k x_k sin(beta_k + Phi_k)`` with
  ``Phi_k = sum_{j<k} 2 beta_j``.
- Eq. (20) prints ``F_Pi = P/2 pi D^2 sin^alpha/2``; only ``sin(alpha/2)`` makes the two
  sides of eq. (20)'s first line agree, and it is eq. (10)'s area difference with
  ``beta = alpha/2``. Then ``F_1i = dP pi D^2 / 4 - dP pi D^2 sin^2(alpha/2) / 2
  = dP (pi D^2 / 4) cos(alpha)``, which is also eq. (26)'s denominator: eqs. (20) and (26)
  agree.
- Eq. (25) writes ``r`` where eq. (24) writes ``R``; eq. (25) is the exact solution of
  eq. (24) with ``r = R``, the FAE circle radius (the residual is tested to 1e-12).
- Eq. (22) gives FAE 1 the moment arm ``R cos(theta)``, while eqs. (1)-(3) put FAE 3 at
  ``Delta R = R cos(theta)`` (phase 0). The moment arm is a geometric fact of where each FAE
  sits, so the self-consistent choice uses the phases of eqs. (1)-(3)
  (:data:`model.kinematics.PHASES_RAD`); the printed order is :data:`EQ22_PRINTED_PHASES_RAD`.
- Eq. (26) is implicit: its right side holds ``sum M_i``, and eq. (20)'s ``M_i`` grows with
  the unknown ``dP_i``. Here eqs. (20)-(23) are solved as the 3x3 linear system they are
  (never singular for alpha < 90 deg: its determinant is proportional to
  ``cos(alpha)^2 * pi D^2 / 4``); :func:`increments_eq26_printed` evaluates eq. (26) as
  printed, which reproduces the solution when fed that solution's ``sum M_i``.
- Eq. (23) demands zero moment out of the bending plane. For arbitrary given increments
  that moment is generally not zero; :func:`load_for_increments` reports it
  (``out_of_plane_moment_nmm``) as the moment the fixture must supply.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from model import _checks, kinematics
from model.parameters import DEFAULT_PARAMETERS, RobotParameters

#: The phases eq. (22) prints for FAEs (1, 2, 3): FAE 1 at phase 0 (see module doc).
EQ22_PRINTED_PHASES_RAD = np.array([0.0, 2.0 * math.pi / 3.0, 4.0 * math.pi / 3.0])

#: Bending angles the statics hold for, in both directions (increments -> load and back):
#: at 90 deg the pressure force normal to the platform (eq. (20), ``cos(alpha)``) vanishes and
#: beyond it reverses, so the platform-normal output force of eq. (21) loses its meaning.
ALPHA_RANGE_RAD = _checks.Interval(0.0, 0.5 * math.pi, "rad", high_open=True)
MAX_ALPHA_FOR_INCREMENTS_RAD = ALPHA_RANGE_RAD.high


def secant_length_eq6(arc_mm: ArrayLike, beta_rad: ArrayLike) -> NDArray[np.float64]:
    """Eq. (6): chord ``x_0 = x sin(beta) / beta`` of a unit of arc x bent by 2 beta."""
    arc = _checks.as_float_array("arc_mm", arc_mm)
    beta = _checks.as_float_array("beta_rad", beta_rad)
    return arc * np.sinc(beta / np.pi)


def layer_balance_eq7_9(
    f_t0: ArrayLike,
    f_s0: ArrayLike,
    m_0: ArrayLike,
    f_p1: ArrayLike,
    beta_rad: ArrayLike,
    x0_mm: ArrayLike,
) -> NDArray[np.float64]:
    """Eqs. (7)-(9) as printed: (F_t1, F_s1, M_1) of one FAU, stacked on the last axis."""
    f_t0, f_s0, m_0, f_p1, beta, x0 = (
        np.asarray(v, dtype=float) for v in (f_t0, f_s0, m_0, f_p1, beta_rad, x0_mm)
    )
    c2, s2, c1, s1 = np.cos(2 * beta), np.sin(2 * beta), np.cos(beta), np.sin(beta)
    f_t1 = -f_s0 * s2 + f_p1 * c1 + f_t0 * c2
    f_s1 = f_s0 * c2 + f_p1 * s1 + f_t0 * s2
    m_1 = -f_s0 * x0 * s1 + f_t0 * x0 * c1 + f_p1 * x0 / 2.0 + m_0
    return np.stack(np.broadcast_arrays(f_t1, f_s1, m_1), axis=-1)


def pressure_area_force_eq10(
    pressure_mpa: ArrayLike, diameter_mm: ArrayLike, beta_rad: ArrayLike
) -> NDArray[np.float64]:
    """Eq. (10): ``F_P1 = F_P10 - F_P20 = -(P/2) pi D^2 sin(beta)`` (N)."""
    p, d, beta = (np.asarray(v, dtype=float) for v in (pressure_mpa, diameter_mm, beta_rad))
    return -0.5 * p * math.pi * d * d * np.sin(beta)


def cavity_force_eq11(pressure_mpa: ArrayLike, diameter_mm: ArrayLike) -> NDArray[np.float64]:
    """Eq. (11)'s ``F = (P/4) pi D^2`` (N): pressure on the FAU's end face."""
    p, d = np.asarray(pressure_mpa, dtype=float), np.asarray(diameter_mm, dtype=float)
    return 0.25 * p * math.pi * d * d


def transfer_matrix_eq17(beta_rad: ArrayLike, x_mm: ArrayLike) -> NDArray[np.float64]:
    """Eq. (17): layer force-transfer matrix A_n (..., 3, 3) acting on (F_t, F_load, M).

    Args:
        beta_rad: half the layer's bending angle (rad).
        x_mm: the layer's secant length (mm), eq. (6).
    """
    beta = _checks.as_float_array("beta_rad", beta_rad)
    x = _checks.as_float_array("x_mm", x_mm)
    beta, x = np.broadcast_arrays(beta, x)
    a = np.zeros((*beta.shape, 3, 3))
    a[..., 0, 0] = a[..., 1, 1] = np.cos(2 * beta)
    a[..., 0, 1] = -np.sin(2 * beta)
    a[..., 1, 0] = np.sin(2 * beta)
    a[..., 2, 0] = x * np.cos(beta)
    a[..., 2, 1] = -x * np.sin(beta)
    a[..., 2, 2] = 1.0
    return a


def transfer_product_numeric(betas_rad: ArrayLike, xs_mm: ArrayLike) -> NDArray[np.float64]:
    """Eq. (18): ``A_{m-1} ... A_1 A_0`` by matrix products; layers on the last axis."""
    a = transfer_matrix_eq17(betas_rad, xs_mm)
    product = np.broadcast_to(np.eye(3), (*a.shape[:-3], 3, 3)).copy()
    for k in range(a.shape[-3]):
        product = a[..., k, :, :] @ product
    return product


def transfer_product_eq19(betas_rad: ArrayLike, xs_mm: ArrayLike) -> NDArray[np.float64]:
    """Eq. (19) in closed form (index shift and ``B_m, C_m`` as in the module doc)."""
    betas = _checks.as_float_array("betas_rad", betas_rad)
    xs = _checks.as_float_array("xs_mm", xs_mm)
    betas, xs = np.broadcast_arrays(betas, xs)
    turned = np.cumsum(2.0 * betas, axis=-1) - 2.0 * betas  # Phi_k, angle before layer k
    total = 2.0 * betas.sum(axis=-1)
    out = np.zeros((*betas.shape[:-1], 3, 3))
    out[..., 0, 0] = out[..., 1, 1] = np.cos(total)
    out[..., 0, 1] = -np.sin(total)
    out[..., 1, 0] = np.sin(total)
    out[..., 2, 0] = np.sum(xs * np.cos(betas + turned), axis=-1)
    out[..., 2, 1] = -np.sum(xs * np.sin(betas + turned), axis=-1)
    out[..., 2, 2] = 1.0
    return out


def fae_transfer_eq18(
    alpha_rad: ArrayLike, length_mm: ArrayLike, layers: int
) -> NDArray[np.float64]:
    """Eq. (18) for a whole FAE of ``layers`` equal FAUs bent by alpha with arc length L.

    Each layer bends by ``2 beta = alpha / layers`` over the arc ``L / layers``; its secant
    is eq. (6). Returns the product (..., 3, 3) mapping the tip's (F_t0, F_load0, M_0) to the
    base's (F_tm, F_sm, M_m).
    """
    if not (isinstance(layers, int) and layers >= 1):
        raise ValueError(f"layers = {layers!r} is not allowed: integer >= 1")
    alpha = _checks.nonnegative("alpha_rad", alpha_rad)
    length = _checks.positive("length_mm", length_mm)
    beta = np.broadcast_to((alpha / (2.0 * layers))[..., None], (*alpha.shape, layers))
    x0 = secant_length_eq6(length / layers, alpha / (2.0 * layers))[..., None]
    return transfer_product_eq19(beta, np.broadcast_to(x0, beta.shape))


class PressureLoads(NamedTuple):
    """Eq. (20) per FAE (..., 3): forces in N, moments in N*mm."""

    normal_n: NDArray[np.float64]  # F_1i, normal to the platform
    tangential_n: NDArray[np.float64]  # F_2i
    moment_nmm: NDArray[np.float64]  # M_i


def normal_force_per_pressure(alpha_rad: ArrayLike, diameter_mm: float) -> NDArray[np.float64]:
    """``F_1i / dP_i = pi D^2/4 - pi D^2 sin^2(alpha/2)/2 = (pi D^2/4) cos(alpha)`` (mm^2).

    Eq. (20)'s first line and eq. (26)'s denominator (they agree).
    """
    alpha = np.asarray(alpha_rad, dtype=float)
    return 0.25 * math.pi * diameter_mm**2 * np.cos(alpha)


def pressure_loads_eq20(
    increments_mpa: ArrayLike, alpha_rad: ArrayLike, lengths_mm: ArrayLike, diameter_mm: float
) -> PressureLoads:
    """Eq. (20): loads of pressure increments dP_i (MPa) on a FAE bent by alpha.

    ``F_Pi = (dP_i/2) pi D^2 sin(alpha/2)`` (see module doc for the printed typo),
    ``F_1i = pi dP_i D^2 / 4 - sin(alpha/2) F_Pi``, ``F_2i = cos(alpha/2) F_Pi``,
    ``M_i = -F_Pi (x_i/alpha) sin(alpha/2)`` with ``x_i`` the FAE length; ``x_i/alpha``
    times ``sin(alpha/2)`` is evaluated through ``sinc`` (finite, 0 at alpha = 0).
    """
    dp = np.asarray(increments_mpa, dtype=float)
    alpha = np.asarray(alpha_rad, dtype=float)[..., None]
    x = np.asarray(lengths_mm, dtype=float)
    half = 0.5 * alpha
    f_p = 0.5 * dp * math.pi * diameter_mm**2 * np.sin(half)
    normal = 0.25 * dp * math.pi * diameter_mm**2 - np.sin(half) * f_p
    tangential = np.cos(half) * f_p
    x_over_alpha_sin = 0.5 * x * np.sinc(half / np.pi)  # (x / alpha) sin(alpha/2)
    return PressureLoads(normal, tangential, -f_p * x_over_alpha_sin)


def platform_matrix_eq24(
    theta_rad: ArrayLike, radius_mm: float, phases_rad: ArrayLike = kinematics.PHASES_RAD
) -> NDArray[np.float64]:
    """Eq. (24)'s matrix (..., 3, 3): rows (1, 1, 1), ``R cos(theta + phi_i)``,
    ``R sin(theta + phi_i)`` (eqs. (21)-(23)); phases of eqs. (1)-(3) by default."""
    theta = np.asarray(theta_rad, dtype=float)[..., None]
    angles = theta + np.asarray(phases_rad, dtype=float)
    ones = np.ones_like(angles)
    return np.stack([ones, radius_mm * np.cos(angles), radius_mm * np.sin(angles)], axis=-2)


def solve_platform_eq25(
    force_n: ArrayLike,
    net_moment_nmm: ArrayLike,
    theta_rad: ArrayLike,
    radius_mm: float,
    phases_rad: ArrayLike = kinematics.PHASES_RAD,
) -> NDArray[np.float64]:
    """Eq. (25) with r = R: ``F_1i = F_1/3 + 2 (M - sum M_i) cos(theta + phi_i) / (3 R)``.

    Args:
        force_n: F_1, the platform's normal output force (N).
        net_moment_nmm: ``M - sum_i M_i`` (N*mm), eq. (22)'s right side.
    """
    f1 = np.asarray(force_n, dtype=float)[..., None]
    net = np.asarray(net_moment_nmm, dtype=float)[..., None]
    theta = np.asarray(theta_rad, dtype=float)[..., None]
    angles = theta + np.asarray(phases_rad, dtype=float)
    return f1 / 3.0 + 2.0 * net * np.cos(angles) / (3.0 * radius_mm)


def increments_eq26_printed(
    force_n: ArrayLike,
    net_moment_nmm: ArrayLike,
    theta_rad: ArrayLike,
    alpha_rad: ArrayLike,
    radius_mm: float,
    diameter_mm: float,
    phases_rad: ArrayLike = kinematics.PHASES_RAD,
) -> NDArray[np.float64]:
    """Eq. (26) as printed (r = R): increments (MPa) for a given ``M - sum M_i``."""
    per = normal_force_per_pressure(alpha_rad, diameter_mm)[..., None]
    return solve_platform_eq25(force_n, net_moment_nmm, theta_rad, radius_mm, phases_rad) / per


class PlatformLoad(NamedTuple):
    """Output load of the platform and the per-group loads that make it (N, N*mm, MPa)."""

    increments_mpa: NDArray[np.float64]  # (..., 3) dP_i
    force_n: NDArray[np.float64]  # F_1, eq. (21)
    moment_nmm: NDArray[np.float64]  # M, eq. (22)
    out_of_plane_moment_nmm: NDArray[np.float64]  # left side of eq. (23)
    group_normal_n: NDArray[np.float64]  # (..., 3) F_1i
    group_tangential_n: NDArray[np.float64]  # (..., 3) F_2i
    group_moment_nmm: NDArray[np.float64]  # (..., 3) M_i


def _check_attitude(theta_rad: ArrayLike, alpha_rad: ArrayLike, length_mm: ArrayLike,
                    params: RobotParameters) -> tuple[NDArray, NDArray, NDArray]:
    theta = _checks.as_float_array("theta_rad", theta_rad)
    alpha = _checks.nonnegative("alpha_rad", alpha_rad)
    lengths = kinematics.lengths_from_attitude(theta, alpha, length_mm, params.radius_mm)
    if not (lengths > 0.0).all():
        bound = kinematics.shortest_fae_shortening_mm(theta, alpha, params.radius_mm)
        raise ValueError(
            f"length_mm = {length_mm} with alpha_rad = {alpha_rad} and theta_rad = {theta_rad} "
            f"gives an FAE length <= 0: need length_mm > radius_mm * alpha_rad * "
            f"max_i cos(theta_rad + phi_i) = {np.max(bound):.6g} mm"
        )
    # After the lengths, so an impossible bend is named as such whatever its angle.
    alpha = _checks.within("alpha_rad", alpha, ALPHA_RANGE_RAD)
    return theta, alpha, lengths


def load_for_increments(
    theta_rad: ArrayLike,
    alpha_rad: ArrayLike,
    length_mm: ArrayLike,
    increments_mpa: ArrayLike,
    params: RobotParameters = DEFAULT_PARAMETERS,
) -> PlatformLoad:
    """Output force and moment for pressure increments (..., 3) at a fixed attitude.

    Eq. (20) per group, then F_1 by eq. (21), M by eq. (22) (``M = sum F_1i R cos(theta +
    phi_i) + sum M_i``) and the out-of-plane moment, eq. (23)'s left side. alpha must be in
    :data:`ALPHA_RANGE_RAD`, the range :func:`increments_for_load` holds for.
    """
    theta, alpha, lengths = _check_attitude(theta_rad, alpha_rad, length_mm, params)
    dp = _checks.triplets("increments_mpa", increments_mpa)
    loads = pressure_loads_eq20(dp, alpha, lengths, params.fae_diameter_mm)
    matrix = platform_matrix_eq24(theta, params.radius_mm)
    rows = np.einsum("...ij,...j->...i", matrix, loads.normal_n)
    moment = rows[..., 1] + loads.moment_nmm.sum(axis=-1)
    return PlatformLoad(dp, rows[..., 0], moment, rows[..., 2], *loads)


def increments_for_load(
    theta_rad: ArrayLike,
    alpha_rad: ArrayLike,
    length_mm: ArrayLike,
    force_n: ArrayLike,
    moment_nmm: ArrayLike = 0.0,
    params: RobotParameters = DEFAULT_PARAMETERS,
) -> PlatformLoad:
    """Pressure increments (MPa) for a required output force F_1 (N) and moment M (N*mm).

    Solves eqs. (21)-(23) with eq. (20)'s ``F_1i = k dP_i`` and ``M_i = -m_i dP_i`` as the
    linear system ``sum k dP_i = F_1``, ``sum (k R cos(theta+phi_i) - m_i) dP_i = M``,
    ``sum k R sin(theta+phi_i) dP_i = 0`` (eq. (26) made explicit). alpha must be < 90 deg.
    """
    theta, alpha, lengths = _check_attitude(theta_rad, alpha_rad, length_mm, params)
    f1 = _checks.as_float_array("force_n", force_n)
    m = _checks.as_float_array("moment_nmm", moment_nmm)
    unit = pressure_loads_eq20(np.ones(lengths.shape), alpha, lengths, params.fae_diameter_mm)
    matrix = platform_matrix_eq24(theta, params.radius_mm) * unit.normal_n[..., None, :]
    matrix[..., 1, :] += unit.moment_nmm  # moves -sum M_i to the left side of eq. (22)
    rhs = np.stack(np.broadcast_arrays(f1, m, np.zeros_like(f1)), axis=-1)
    shape = np.broadcast_shapes(matrix.shape[:-2], rhs.shape[:-1])
    dp = np.linalg.solve(
        np.broadcast_to(matrix, (*shape, 3, 3)), np.broadcast_to(rhs, (*shape, 3))[..., None]
    )[..., 0]
    return load_for_increments(theta, alpha, np.asarray(length_mm, dtype=float), dp, params)
