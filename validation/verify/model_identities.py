"""The closed-form model's identities: round trips, the kinematics' inverse, statics vs the
kinematics (virtual work), and the paper's own claim the default radius rests on.

``model`` is called through its core API in MPa and radians.
"""

from __future__ import annotations

import math

import numpy as np

from model import chain, kinematics, law, pose, statics
from model.parameters import DEFAULT_PARAMETERS, KPA_PER_MPA
from validation.verify.core import Check, Measurement

P = DEFAULT_PARAMETERS
R = P.radius_mm


def _pressure_grid(n: int = 9, top_kpa: float = 66.0) -> np.ndarray:
    axis = np.linspace(0.0, top_kpa / KPA_PER_MPA, n)
    return np.stack(np.meshgrid(axis, axis, axis, indexing="ij"), axis=-1).reshape(-1, 3)


def chain_round_trip() -> Measurement:
    pressures = _pressure_grid()
    fwd = chain.forward(pressures)
    back = chain.inverse(fwd.theta_rad, fwd.alpha_rad, fwd.length_mm)
    error_kpa = np.abs(back.pressures_mpa - pressures) * KPA_PER_MPA
    return Measurement(float(np.nanmax(error_kpa)), "0-66 kPa per group",
                       {"poses": int(pressures.shape[0]),
                        "all_feasible": bool(back.feasible.all())})


def kinematics_round_trip() -> Measurement:
    rng = np.random.default_rng(2)
    theta = rng.uniform(-math.pi, math.pi, 500)
    alpha = rng.uniform(0.01, 1.5, 500)
    length = rng.uniform(80.0, 150.0, 500)
    att = kinematics.attitude_from_lengths(
        kinematics.lengths_from_attitude(theta, alpha, length, R), R)
    dtheta = np.abs(np.angle(np.exp(1j * (att.theta_rad - theta))))
    worst = max(float(dtheta.max()), float(np.abs(att.alpha_rad - alpha).max()))
    return Measurement(worst, "alpha in [0.01, 1.5] rad", {
        "length_error_mm": float(np.abs(att.length_mm - length).max())})


def eq5_printed_deviation() -> Measurement:
    lengths = kinematics.lengths_from_attitude(0.0, 0.5, 100.0, R)
    theta_printed, _, _ = kinematics.attitude_from_lengths_paper_eq5(lengths - 75.0, R)
    return Measurement(abs(math.degrees(float(theta_printed))), "theta = 0, alpha = 0.5 rad",
                       {"theta_printed_deg": math.degrees(float(theta_printed))})


def pose_arc_lengths() -> Measurement:
    """Chord from each FAE's base point to its platform point = chord of an arc of L_i."""
    rng = np.random.default_rng(3)
    worst = 0.0
    for _ in range(50):
        theta, alpha, length = rng.uniform(-3, 3), rng.uniform(0.05, 1.5), rng.uniform(80, 150)
        position, rotation = pose.platform_pose(theta, alpha, length)
        lengths = kinematics.lengths_from_attitude(theta, alpha, length, R)
        for psi, li in zip(kinematics.AZIMUTHS_RAD, lengths, strict=True):
            base = np.array([R * math.cos(psi), R * math.sin(psi), 0.0])
            top = position + rotation @ base
            chord_arc = 2.0 * (li / alpha) * math.sin(0.5 * alpha)
            worst = max(worst, abs(float(np.linalg.norm(top - base)) - chord_arc))
    return Measurement(worst, "alpha in [0.05, 1.5] rad")


def platform_matrix_vs_kinematics() -> Measurement:
    """Eq. (24)'s matrix = the Jacobian of eqs. (1)-(3) (virtual work of the FAE forces):
    rows dL_i/dL, -dL_i/d(alpha), dL_i/d(gamma) with gamma an out-of-plane bend."""
    rng = np.random.default_rng(4)
    worst, h = 0.0, 1e-6
    for _ in range(20):
        theta, alpha, length = rng.uniform(-3, 3), rng.uniform(0.1, 1.4), rng.uniform(90, 140)
        bend = alpha * np.array([math.cos(theta), math.sin(theta)])
        across = np.array([-math.sin(theta), math.cos(theta)])

        def lengths(d_length: float = 0.0, d_alpha: float = 0.0, d_gamma: float = 0.0,
                    bend=bend, across=across, theta=theta, length=length):
            b = bend * (1.0 + d_alpha / np.linalg.norm(bend)) + d_gamma * across
            return kinematics.lengths_from_attitude(math.atan2(b[1], b[0]),
                                                    float(np.hypot(*b)), length + d_length, R)

        jac = np.stack([(lengths(d_length=h) - lengths(d_length=-h)) / (2 * h),
                        -(lengths(d_alpha=h) - lengths(d_alpha=-h)) / (2 * h),
                        (lengths(d_gamma=h) - lengths(d_gamma=-h)) / (2 * h)])
        matrix = statics.platform_matrix_eq24(theta, R)
        worst = max(worst, float(np.abs(matrix - jac).max()) / R)
    return Measurement(worst, "alpha in [0.1, 1.4] rad")


def eq25_solves_eq24() -> Measurement:
    rng = np.random.default_rng(5)
    worst = 0.0
    for _ in range(50):
        theta, f1, net = rng.uniform(-3, 3), rng.uniform(-50, 50), rng.uniform(-2000, 2000)
        forces = statics.solve_platform_eq25(f1, net, theta, R)
        residual = statics.platform_matrix_eq24(theta, R) @ forces - np.array([f1, net, 0.0])
        worst = max(worst, float(np.abs(residual).max()) / (1.0 + abs(f1) + abs(net)))
    return Measurement(worst)


def statics_round_trip() -> Measurement:
    rng = np.random.default_rng(6)
    worst = 0.0
    for _ in range(50):
        theta, alpha = rng.uniform(-3, 3), rng.uniform(0.0, 1.4)
        length = float(chain.length_at_lowest_pressure(theta, alpha)) + rng.uniform(0, 20)
        f1, moment = rng.uniform(-20, 20), rng.uniform(-500, 500)
        sol = statics.increments_for_load(theta, alpha, length, f1, moment)
        back = statics.load_for_increments(theta, alpha, length, sol.increments_mpa)
        worst = max(worst, abs(float(back.force_n) - f1) / (1 + abs(f1)),
                    abs(float(back.moment_nmm) - moment) / (1 + abs(moment)),
                    abs(float(back.out_of_plane_moment_nmm)) / (1 + abs(moment)))
    return Measurement(worst, "alpha in [0, 80] deg")


def eq19_vs_eq18() -> Measurement:
    rng = np.random.default_rng(7)
    betas, xs = rng.uniform(-0.8, 0.8, (20, 5)), rng.uniform(0, 40, (20, 5))
    numeric = statics.transfer_product_numeric(betas, xs)
    closed = statics.transfer_product_eq19(betas, xs)
    return Measurement(float(np.abs(numeric - closed).max() / np.abs(numeric).max()))


def straight_force() -> Measurement:
    """At alpha = 0 the output force is the pressure on the three cavity sections."""
    dp = np.array([0.01, 0.02, 0.005])
    load = statics.load_for_increments(0.0, 0.0, 100.0, dp)
    exact = float(dp.sum()) * math.pi * P.fae_diameter_mm**2 / 4.0
    return Measurement(abs(float(load.force_n) - exact) / exact, "alpha = 0",
                       {"force_n": float(load.force_n), "exact_n": exact})


def law_fit_round_trip() -> Measurement:
    pressures_kpa = np.linspace(0.0, 60.0, 13)
    c = P.law.coefficients_mm
    data = c[0] + c[1] * pressures_kpa + c[2] * pressures_kpa**2
    fit = law.fit_law(pressures_kpa, data, 2, zero_offset=False)
    return Measurement(float(np.abs(np.array(fit.law.coefficients_mm) - c).max()
                             / np.abs(c).max()), "0-60 kPa")


def paper_one_group_claim() -> Measurement:
    """Section VI: one group inflated to about 40 kPa bends the platform about 60 degrees."""
    r = chain.forward(np.array([40.0, 0.0, 0.0]) / KPA_PER_MPA)
    alpha = math.degrees(float(r.alpha_rad))
    return Measurement(abs(alpha - 60.0), "one group at 40 kPa", {"alpha_deg": alpha})


def checks() -> list[Check]:
    """This group's catalogue."""
    return [
        Check("model.chain.round_trip", "inverse chain after the forward chain returns the "
              "pressures (9^3 grid, 0-66 kPa; kPa)", "round trip", 1e-9, chain_round_trip,
              unit="kPa"),
        Check("model.kinematics.round_trip", "self-consistent inverse of eqs. (1)-(3) "
              "(kinematics.attitude_from_lengths) recovers theta and alpha (rad)",
              "round trip", 1e-12, kinematics_round_trip, unit="rad"),
        Check("model.kinematics.eq5_printed_deviation", "the printed eq. (5) theta does not "
              "invert eqs. (1)-(3) (documented deviation): its error at theta = 0, deg",
              "closed form", 10.0, eq5_printed_deviation, unit="deg", compare=">="),
        Check("model.pose.arc_lengths", "platform pose: each FAE's base-to-platform chord is "
              "the chord of a circular arc of length L_i from eqs. (1)-(3) (mm)",
              "closed form", 1e-9, pose_arc_lengths, unit="mm"),
        Check("model.statics.eq24_vs_kinematics", "eq. (24)'s matrix equals the Jacobian of "
              "eqs. (1)-(3) by finite differences (virtual work), relative to R",
              "finite differences", 1e-6, platform_matrix_vs_kinematics),
        Check("model.statics.eq25_solves_eq24", "eq. (25) (r = R) solves eq. (24)",
              "closed form", 1e-12, eq25_solves_eq24),
        Check("model.statics.round_trip", "increments for a required force and moment give "
              "that load back, and zero out-of-plane moment (eq. (23))", "round trip", 1e-9,
              statics_round_trip),
        Check("model.statics.eq19_vs_eq18", "closed-form transfer product eq. (19) equals the "
              "matrix product eq. (18)", "closed form", 1e-12, eq19_vs_eq18),
        Check("model.statics.straight_force", "at alpha = 0 the output force is sum dP pi D^2/4 "
              "(eq. (20) at alpha = 0)", "closed form", 1e-12, straight_force),
        Check("model.law.fit_round_trip", "fitting the law to points of the paper's law "
              "recovers its coefficients", "round trip", 1e-9, law_fit_round_trip),
        Check("model.paper.one_group_60deg", "one group at 40 kPa bends about 60 deg (section "
              "VI; the default R = 38 mm was derived from it, so this checks law + "
              "kinematics + R together), |alpha - 60| in deg", "published data", 2.0,
              paper_one_group_claim, unit="deg"),
    ]
