"""Statics, eqs. (6)-(26): transfer matrices, pressure loads, platform equilibrium."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from model import statics
from model.kinematics import AZIMUTHS_RAD, PHASES_RAD, lengths_from_attitude
from model.parameters import DEFAULT_PARAMETERS

R, D = DEFAULT_PARAMETERS.radius_mm, DEFAULT_PARAMETERS.fae_diameter_mm
angle = st.floats(-math.pi, math.pi)


@settings(deadline=None, max_examples=150)
@given(st.integers(1, 8).flatmap(lambda m: st.tuples(
    arrays(float, m, elements=st.floats(-0.8, 0.8)), arrays(float, m, elements=st.floats(0, 40))
)))
def test_transfer_product_closed_form_eq19_equals_numeric_product_eq18(layers):
    betas, xs = layers
    np.testing.assert_allclose(
        statics.transfer_product_eq19(betas, xs),
        statics.transfer_product_numeric(betas, xs),
        rtol=0,
        atol=1e-12 * (1 + xs.sum()),
    )


def test_transfer_product_of_one_layer_is_eq17():
    np.testing.assert_allclose(
        statics.transfer_product_numeric([0.3], [12.0]), statics.transfer_matrix_eq17(0.3, 12.0)
    )


@settings(deadline=None, max_examples=100)
@given(st.floats(-50, 50), st.floats(-50, 50), st.floats(-500, 500), st.floats(0, 0.07),
       st.floats(0.0, 0.7), st.floats(5, 30))
def test_eqs_7_to_11_reduce_to_eqs_12_to_14_and_matrix_eq17(f_t0, f_load0, m_0, p, beta, x):
    x0 = float(statics.secant_length_eq6(x, beta))
    f = float(statics.cavity_force_eq11(p, D))
    f_p1 = float(statics.pressure_area_force_eq10(p, D, beta))
    printed = statics.layer_balance_eq7_9(f_t0, f_load0 - f, m_0, f_p1, beta, x0)
    # Eqs. (12)-(14): the pressure terms cancel except -F in F_s1.
    reduced = statics.transfer_matrix_eq17(beta, x0) @ np.array([f_t0, f_load0, m_0])
    reduced[1] -= f
    np.testing.assert_allclose(printed, reduced, atol=1e-9)


def test_fae_transfer_straight_is_a_lever_and_bent_turns_the_force():
    # Straight FAE of length L: forces pass unchanged, M gains F_t * L (lever arm L).
    product = statics.fae_transfer_eq18(0.0, 90.0, 3)
    np.testing.assert_allclose(product @ [2.0, 5.0, 7.0], [2.0, 5.0, 7.0 + 2.0 * 90.0])
    # Bent: the force vector (F_t, F_s) turns by alpha, its magnitude is conserved.
    out = statics.fae_transfer_eq18(0.9, 90.0, 3) @ np.array([2.0, 5.0, 7.0])
    assert math.hypot(out[0], out[1]) == pytest.approx(math.hypot(2.0, 5.0), rel=1e-14)
    assert math.atan2(out[1], out[0]) - math.atan2(5.0, 2.0) == pytest.approx(0.9)
    # The moment arm of F_t is the chord projected as in eqs. (16)-(17): for many layers it
    # tends to the arc's sine integral L sin(alpha)/alpha.
    fine = statics.fae_transfer_eq18(0.9, 90.0, 400)
    assert fine[2, 0] == pytest.approx(90.0 * math.sin(0.9) / 0.9, rel=1e-5)
    with pytest.raises(ValueError, match=r"layers = 0 is not allowed"):
        statics.fae_transfer_eq18(0.9, 90.0, 0)


def test_secant_length_eq6():
    assert float(statics.secant_length_eq6(10.0, 0.0)) == 10.0
    assert float(statics.secant_length_eq6(10.0, 0.5)) == pytest.approx(10 * math.sin(0.5) / 0.5)


@pytest.mark.parametrize("alpha", [0.0, 0.3, 1.0, 1.5])
def test_eq20_normal_force_equals_eq26_denominator(alpha):
    dp = 0.02
    loads = statics.pressure_loads_eq20(np.full(3, dp), alpha, np.full(3, 100.0), D)
    eq26_denominator = math.pi * D**2 / 4 - math.pi * D**2 * math.sin(0.5 * alpha) ** 2 / 2
    np.testing.assert_allclose(loads.normal_n, dp * eq26_denominator, rtol=1e-14)
    np.testing.assert_allclose(loads.normal_n, dp * math.pi * D**2 / 4 * math.cos(alpha),
                               rtol=1e-12, atol=1e-15)


def test_eq20_typo_only_sin_half_alpha_makes_both_sides_agree():
    # Eq. (20) line 1: F_1i = F_pdi - sin(a/2) F_Pi = dP pi D^2 (1/4 - sin^2(a/2)/2) as printed.
    alpha, dp = 0.8, 0.01
    rhs = 0.25 * dp * math.pi * D**2 - 0.5 * math.pi * dp * D**2 * math.sin(alpha / 2) ** 2
    f_pd = math.pi * dp * D**2 / 4
    read_half = 0.5 * dp * math.pi * D**2 * math.sin(alpha / 2)  # "sin^alpha/2" = sin(alpha/2)
    read_sin_over_2 = 0.5 * dp * math.pi * D**2 * math.sin(alpha) / 2
    assert f_pd - math.sin(alpha / 2) * read_half == pytest.approx(rhs, rel=1e-14)
    assert abs(f_pd - math.sin(alpha / 2) * read_sin_over_2 - rhs) > 0.01 * abs(rhs)


def test_eq20_moment_is_finite_at_alpha_zero_and_matches_formula():
    loads = statics.pressure_loads_eq20(np.full(3, 0.01), 0.0, np.full(3, 90.0), D)
    np.testing.assert_array_equal(loads.moment_nmm, 0.0)
    alpha, x = 0.6, np.array([80.0, 90.0, 100.0])
    loads = statics.pressure_loads_eq20(np.full(3, 0.01), alpha, x, D)
    expected = -0.5 * math.pi * 0.01 * D**2 * x / alpha * math.sin(alpha / 2) ** 2
    np.testing.assert_allclose(loads.moment_nmm, expected, rtol=1e-13)


@settings(deadline=None, max_examples=200)
@given(angle, st.floats(-100, 100), st.floats(-5000, 5000), st.floats(5, 100))
def test_eq24_matrix_times_eq25_solution_gives_rhs(theta, f1, net_moment, radius):
    forces = statics.solve_platform_eq25(f1, net_moment, theta, radius)
    matrix = statics.platform_matrix_eq24(theta, radius)
    np.testing.assert_allclose(matrix @ forces, [f1, net_moment, 0.0], rtol=0,
                               atol=1e-12 * (1 + abs(f1) + abs(net_moment)))


def test_eq25_needs_r_equal_to_R():
    # With r != R (eq. (25)'s r read as something else) eq. (24) is not satisfied.
    theta, f1, net = 0.4, 10.0, 300.0
    matrix = statics.platform_matrix_eq24(theta, R)
    forces_r_half = f1 / 3 + 2 * net * np.cos(theta + PHASES_RAD) / (3 * R / 2)
    assert abs((matrix @ forces_r_half)[1] - net) > 100.0


def test_eq22_printed_numbering_swaps_faes_1_and_3():
    theta = 0.7
    printed = statics.platform_matrix_eq24(theta, R, statics.EQ22_PRINTED_PHASES_RAD)
    ours = statics.platform_matrix_eq24(theta, R)
    np.testing.assert_allclose(printed[:, [2, 1, 0]], ours, atol=1e-13)
    # The geometric moment arm of FAE i (its centre projected on the bending direction,
    # azimuths of the pose) is ours, not the printed one.
    arm = R * np.cos(AZIMUTHS_RAD - theta)
    np.testing.assert_allclose(ours[1], arm, atol=1e-12)
    assert np.abs(printed[1] - arm).max() > 1.0


@settings(deadline=None, max_examples=100)
@given(angle, st.floats(0.0, 1.4), st.floats(100, 150), st.floats(-50, 50),
       st.floats(-2000, 2000))
def test_increments_for_load_round_trip(theta, alpha, length, f1, moment):
    sol = statics.increments_for_load(theta, alpha, length, f1, moment)
    back = statics.load_for_increments(theta, alpha, length, sol.increments_mpa)
    assert float(back.force_n) == pytest.approx(f1, abs=1e-9)
    assert float(back.moment_nmm) == pytest.approx(moment, abs=1e-8)
    assert abs(float(back.out_of_plane_moment_nmm)) < 1e-8
    # Eq. (26) as printed reproduces the solution once fed the solution's sum of M_i.
    printed = statics.increments_eq26_printed(
        f1, moment - sol.group_moment_nmm.sum(), theta, alpha, R, D
    )
    np.testing.assert_allclose(printed, sol.increments_mpa, rtol=1e-9, atol=1e-12)


def test_fig13_larger_alpha_gives_smaller_force_at_equal_increments():
    dp = np.array([0.02, 0.02, 0.0])  # groups 1 and 2 pressurized, as in Fig. 13
    forces = [
        float(statics.load_for_increments(0.0, math.radians(a), 100.0, dp).force_n)
        for a in (15, 30, 45)
    ]
    assert forces[0] > forces[1] > forces[2] > 0
    assert forces[0] == pytest.approx(0.04 * math.pi * D**2 / 4 * math.cos(math.radians(15)))


def test_force_is_linear_in_the_increments():
    rng = np.random.default_rng(5)
    a, b = rng.uniform(0, 0.03, (2, 3))
    load = lambda dp: statics.load_for_increments(0.3, 0.5, 110.0, dp)  # noqa: E731
    for field in ("force_n", "moment_nmm", "out_of_plane_moment_nmm"):
        fa, fb, fab = (float(getattr(load(x), field)) for x in (a, b, a + b))
        assert fab == pytest.approx(fa + fb, rel=1e-12, abs=1e-10)
        assert float(getattr(load(3.0 * a), field)) == pytest.approx(3 * fa, rel=1e-12, abs=1e-10)


def test_force_is_largest_with_all_three_groups_pressurized():
    dp = 0.025
    one, two, three = (
        float(statics.load_for_increments(0.0, math.radians(30), 100.0, inc).force_n)
        for inc in ([dp, 0, 0], [dp, dp, 0], [dp, dp, dp])
    )
    assert three > two > one > 0
    # Fig. 14: at equal alpha a larger sum of increments gives a larger force.
    assert three == pytest.approx(3 * one, rel=1e-12)


def test_statics_lengths_come_from_eqs_1_to_3():
    theta, alpha, length = 0.2, 0.4, 100.0
    load = statics.load_for_increments(theta, alpha, length, [0.01, 0.01, 0.01])
    x = lengths_from_attitude(theta, alpha, length, R)
    expected = -0.5 * math.pi * 0.01 * D**2 * x / alpha * math.sin(alpha / 2) ** 2
    np.testing.assert_allclose(load.group_moment_nmm, expected, rtol=1e-13)


def test_statics_bad_input():
    with pytest.raises(ValueError, match=r"alpha_rad = 1.5708 rad is not allowed: must be in \[0"):
        statics.increments_for_load(0.0, math.pi / 2, 100.0, 10.0)
    with pytest.raises(ValueError, match=r"increments_mpa with shape"):
        statics.load_for_increments(0.0, 0.3, 100.0, [0.01, 0.02])
    with pytest.raises(ValueError, match=r"force_n = nan"):
        statics.increments_for_load(0.0, 0.3, 100.0, float("nan"))
    with pytest.raises(ValueError, match=r"FAE length <= 0"):
        statics.load_for_increments(0.0, 3.0, 50.0, [0.01, 0.0, 0.0])
