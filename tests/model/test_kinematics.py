"""Eqs. (1)-(3) and their inverse; the printed eq. (5) shown inconsistent."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from model.kinematics import (
    AZIMUTHS_RAD,
    attitude_from_lengths,
    attitude_from_lengths_paper_eq5,
    lengths_from_attitude,
)

R = 38.0
lengths_st = st.floats(50.0, 200.0)


@settings(deadline=None, max_examples=200)
@given(lengths_st, lengths_st, lengths_st, st.floats(5.0, 100.0))
def test_lengths_attitude_lengths_round_trip(l1, l2, l3, radius):
    lengths = np.array([l1, l2, l3])
    att = attitude_from_lengths(lengths, radius)
    back = lengths_from_attitude(att.theta_rad, att.alpha_rad, att.length_mm, radius)
    np.testing.assert_allclose(back, lengths, rtol=0, atol=1e-9)


@settings(deadline=None, max_examples=200)
@given(st.floats(-math.pi, math.pi), st.floats(1e-4, 1.5), st.floats(80.0, 200.0))
def test_attitude_lengths_attitude_round_trip(theta, alpha, length):
    att = attitude_from_lengths(lengths_from_attitude(theta, alpha, length, R), R)
    assert att.theta_defined
    assert abs(math.remainder(float(att.theta_rad) - theta, 2 * math.pi)) < 1e-9
    assert abs(float(att.alpha_rad) - alpha) < 1e-9
    assert abs(float(att.length_mm) - length) < 1e-9


def test_alpha_matches_closed_form_sum_of_squared_differences():
    # Independent identity: sum_{i<j} (L_i - L_j)^2 = (9/2) R^2 alpha^2 for eqs. (1)-(3).
    rng = np.random.default_rng(1)
    lengths = rng.uniform(60, 160, (500, 3))
    att = attitude_from_lengths(lengths, R)
    l1, l2, l3 = lengths.T
    s = (l1 - l2) ** 2 + (l2 - l3) ** 2 + (l3 - l1) ** 2
    np.testing.assert_allclose(att.alpha_rad, np.sqrt(s / 4.5) / R, rtol=1e-13)
    np.testing.assert_allclose(att.length_mm, lengths.mean(axis=1), rtol=1e-15)


def test_numbering_and_phases_of_eqs_1_to_3():
    # theta = 0: eq. (1) L3 = L - R alpha (shortest), L1 = L2 = L + R alpha / 2.
    l1, l2, l3 = lengths_from_attitude(0.0, 0.5, 100.0, R)
    assert l3 == pytest.approx(100 - 19.0) and l1 == pytest.approx(100 + 9.5) == l2
    # theta = 90 deg: eq. (2) L2 = L + R alpha sqrt(3)/2, eq. (3) L1 = L - R alpha sqrt(3)/2.
    l1, l2, l3 = lengths_from_attitude(math.pi / 2, 0.5, 100.0, R)
    assert l2 == pytest.approx(100 + 19 * math.sqrt(3) / 2)
    assert l1 == pytest.approx(100 - 19 * math.sqrt(3) / 2)
    assert l3 == pytest.approx(100.0)


@pytest.mark.parametrize("group", [0, 1, 2])
def test_longest_fae_is_on_the_outside_of_the_bend(group):
    lengths = np.full(3, 80.0)
    lengths[group] = 120.0
    att = attitude_from_lengths(lengths, R)
    # FAE i sits at azimuth 2 pi i / 3; the bend points away from the long one.
    expected = AZIMUTHS_RAD[group] + math.pi
    assert abs(math.remainder(float(att.theta_rad) - expected, 2 * math.pi)) < 1e-12
    assert float(att.alpha_rad) == pytest.approx(2 * 40.0 / (3 * R), rel=1e-14)


def test_straight_limit_flags_theta_without_nan_or_warnings():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with np.errstate(all="raise"):
            att = attitude_from_lengths([[90.0, 90.0, 90.0], [90.0, 90.0, 90.0 + 1e-14]], R)
    np.testing.assert_array_equal(att.theta_rad, [0.0, 0.0])
    np.testing.assert_array_equal(att.theta_defined, [False, False])
    assert att.alpha_rad[0] == 0.0 and att.alpha_rad[1] < 1e-15
    att = attitude_from_lengths([90.0, 90.0, 90.1], R)
    assert att.theta_defined


def test_printed_eq5_theta_does_not_invert_eqs_1_to_3():
    rest = 75.0
    for theta in (0.0, math.pi / 2, 2.0):
        lengths = lengths_from_attitude(theta, 0.5, 100.0, R)
        printed_theta, printed_alpha, printed_l = attitude_from_lengths_paper_eq5(
            lengths - rest, R
        )
        # alpha and L (as a mean elongation) of eq. (5) are right ...
        assert float(printed_alpha) == pytest.approx(0.5, rel=1e-12)
        assert float(printed_l) == pytest.approx(100.0 - rest, rel=1e-12)
        # ... its theta is not (theta = 0 comes out as 83.07 deg).
        assert abs(math.remainder(float(printed_theta) - theta, 2 * math.pi)) > 0.3
    lengths = lengths_from_attitude(0.0, 0.5, 100.0, R)
    assert math.degrees(float(attitude_from_lengths_paper_eq5(lengths - rest, R)[0])) == (
        pytest.approx(83.0698, abs=1e-3)
    )
    # Adding the same elongation to every FAE cannot change the bending direction,
    # but it changes the printed theta.
    a = attitude_from_lengths_paper_eq5(lengths - rest, R)[0]
    b = attitude_from_lengths_paper_eq5(lengths - rest + 10.0, R)[0]
    assert abs(float(a - b)) > 0.05
    assert float(attitude_from_lengths(lengths, R).theta_rad) == pytest.approx(0.0, abs=1e-12)


def test_batch_shapes():
    theta = np.zeros((4, 5))
    lengths = lengths_from_attitude(theta, 0.2, 100.0, R)
    assert lengths.shape == (4, 5, 3)
    att = attitude_from_lengths(lengths, R)
    assert att.alpha_rad.shape == (4, 5) and att.theta_defined.shape == (4, 5)


@pytest.mark.parametrize(
    ("lengths", "radius", "match"),
    [
        ([90.0, 90.0], R, r"lengths_mm with shape \(2,\).*need shape \(\.\.\., 3\)"),
        ([90.0, 90.0, 90.0, 1.0], R, r"lengths_mm with shape"),
        ([90.0, float("nan"), 90.0], R, r"lengths_mm = nan is not allowed: must be a finite"),
        ([90.0, -1.0, 90.0], R, r"lengths_mm = -1.0 is not allowed: must be > 0"),
        ([90.0, 90.0, 90.0], -5.0, r"radius_mm = -5.0 is not allowed: must be > 0"),
        ([90.0, 90.0, 90.0], float("inf"), r"radius_mm = inf is not allowed"),
    ],
)
def test_attitude_bad_input(lengths, radius, match):
    with pytest.raises(ValueError, match=match):
        attitude_from_lengths(lengths, radius)


@pytest.mark.parametrize(
    ("args", "match"),
    [
        ((0.0, -0.1, 100.0, R), r"alpha_rad = -0.1 is not allowed: must be >= 0"),
        ((float("nan"), 0.1, 100.0, R), r"theta_rad = nan"),
        ((0.0, 0.1, 0.0, R), r"length_mm = 0.0 is not allowed: must be > 0"),
        ((0.0, 0.1, 100.0, 0.0), r"radius_mm = 0.0 is not allowed"),
        ((0.0, "abc", 100.0, R), r"alpha_rad = 'abc' is not allowed: must be numeric"),
    ],
)
def test_lengths_bad_input(args, match):
    with pytest.raises(ValueError, match=match):
        lengths_from_attitude(*args)
