"""Forward and inverse chains: round trips, feasibility reasons, bad inputs."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from model.chain import (
    ABOVE_MAX,
    NEGATIVE_ELONGATION,
    OK,
    forward_chain,
    inverse_chain,
    inverse_chain_from_position,
    length_at_lowest_pressure,
)
from model.kinematics import AZIMUTHS_RAD, lengths_from_attitude
from model.parameters import PressureLaw, RobotParameters

pressure = st.floats(0.0, 66.0)


@settings(deadline=None, max_examples=200)
@given(pressure, pressure, pressure)
def test_pressures_attitude_pressures_round_trip(p1, p2, p3):
    pressures = np.array([p1, p2, p3])
    fwd = forward_chain(pressures)
    inv = inverse_chain(fwd.theta_rad, fwd.alpha_rad, fwd.length_mm)
    assert bool(inv.feasible), inv.reasons
    np.testing.assert_allclose(inv.pressures_kpa, pressures, rtol=0, atol=1e-9)
    assert inv.reasons == []


@settings(deadline=None, max_examples=100)
@given(pressure, pressure, pressure)
def test_position_inverse_round_trip(p1, p2, p3):
    pressures = np.array([p1, p2, p3])
    fwd = forward_chain(pressures)
    _, inv = inverse_chain_from_position(fwd.position_mm)
    assert bool(inv.feasible)
    np.testing.assert_allclose(inv.pressures_kpa, pressures, atol=1e-6)


@pytest.mark.parametrize("group", [0, 1, 2])
def test_one_group_at_40_kpa(group):
    pressures = np.zeros(3)
    pressures[group] = 40.0
    fwd = forward_chain(pressures)
    e = 2.1458 * 40 - 0.0161 * 40**2  # by hand
    assert float(fwd.alpha_rad) == pytest.approx(2 * e / (3 * 38.0), rel=1e-13)
    assert float(fwd.length_mm) == pytest.approx(75.0 + e / 3, rel=1e-14)
    expected_theta = AZIMUTHS_RAD[group] + math.pi
    assert abs(math.remainder(float(fwd.theta_rad) - expected_theta, 2 * math.pi)) < 1e-12
    np.testing.assert_allclose(fwd.rotation @ fwd.rotation.T, np.eye(3), atol=1e-12)


def test_equal_pressures_are_a_straight_extension():
    fwd = forward_chain([20.0, 20.0, 20.0])
    assert not bool(fwd.theta_defined) and float(fwd.alpha_rad) < 1e-15
    np.testing.assert_allclose(fwd.position_mm, [0, 0, fwd.lengths_mm[0]], atol=1e-9)


def test_batch():
    rng = np.random.default_rng(0)
    p = rng.uniform(0, 60, (4, 5, 3))
    fwd = forward_chain(p)
    assert fwd.position_mm.shape == (4, 5, 3) and fwd.rotation.shape == (4, 5, 3, 3)
    inv = inverse_chain(fwd.theta_rad, fwd.alpha_rad, fwd.length_mm)
    assert inv.feasible.all() and inv.reasons.shape == (4, 5)
    np.testing.assert_allclose(inv.pressures_kpa, p, atol=1e-9)


def test_inverse_reports_negative_elongation_without_clamping():
    inv = inverse_chain(0.0, math.radians(50), 80.0)  # FAE 3 would be 80 - 38*0.87 < 75
    assert not bool(inv.feasible)
    assert inv.status.tolist() == [OK, OK, NEGATIVE_ELONGATION]
    assert np.isnan(inv.pressures_kpa[2]) and np.isfinite(inv.pressures_kpa[:2]).all()
    assert inv.reasons == [
        f"group 3 needs negative elongation ({inv.elongations_mm[2]:.3g} mm); FAEs only extend"
    ]


def test_inverse_reports_pressure_above_a_lowered_max():
    params = RobotParameters(law=PressureLaw(max_pressure_kpa=50.0))
    # Group 2 alone at 60 kPa in the full law -> needs 60 kPa > max 50 kPa.
    fwd = forward_chain([0.0, 60.0, 0.0])
    inv = inverse_chain(fwd.theta_rad, fwd.alpha_rad, fwd.length_mm, params)
    assert inv.status.tolist() == [OK, ABOVE_MAX, OK]
    assert inv.reasons == ["group 2 needs 60 kPa > max 50.00 kPa"]


def test_inverse_reports_elongation_beyond_the_laws_top():
    inv = inverse_chain(math.radians(-60), math.radians(80), 110.0)
    assert inv.status[0] == ABOVE_MAX
    assert any(
        r.startswith("group 1 needs elongation") and "the most the law gives" in r
        and "66.64 kPa" in r for r in inv.reasons
    )


@pytest.mark.parametrize(
    ("pressures", "match"),
    [
        ([40.0, 0.0], r"pressures_kpa with shape \(2,\)"),
        ([40.0, float("nan"), 0.0], r"pressures_kpa = nan"),
        ([70.0, 0.0, 0.0], r"pressures_kpa = 70 kPa is not allowed: must be in \[0, 66.64\] kPa"),
        ([-1.0, 0.0, 0.0], r"pressures_kpa = -1 kPa is not allowed"),
    ],
)
def test_forward_bad_input(pressures, match):
    with pytest.raises(ValueError, match=match):
        forward_chain(pressures)


def test_inverse_bad_input():
    with pytest.raises(ValueError, match=r"alpha_rad = -0.1"):
        inverse_chain(0.0, -0.1, 100.0)
    with pytest.raises(ValueError, match=r"length_mm = nan"):
        inverse_chain(0.0, 0.1, float("nan"))


@settings(deadline=None, max_examples=100)
@given(st.floats(-math.pi, math.pi), st.floats(0.0, 1.2))
def test_length_at_lowest_pressure_puts_the_shortest_fae_at_rest(theta, alpha):
    length = length_at_lowest_pressure(theta, alpha)
    lengths = lengths_from_attitude(theta, alpha, length, 38.0)
    assert float(lengths.min()) == pytest.approx(75.0, abs=1e-9)
    inv = inverse_chain(theta, alpha, length)
    assert float(np.nanmin(inv.pressures_kpa)) == pytest.approx(0.0, abs=1e-6)
