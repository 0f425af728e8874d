"""Pressure-elongation law: the paper's fit, its range, inversion, fitting; parameters."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from model import law
from model.chain import forward_chain
from model.parameters import DEFAULT_PARAMETERS, PressureLaw, RobotParameters

PAPER = PressureLaw()


def test_paper_law_values_by_hand():
    # dL = -0.0161 P^2 + 2.1458 P + 1.1636, offset removed: dL(40) = 85.832 - 25.76.
    assert float(law.elongation_mm(PAPER, 40.0)) == pytest.approx(60.072, abs=1e-12)
    assert float(law.elongation_mm(PAPER, 0.0)) == 0.0
    raw = PressureLaw(zero_offset=False)
    assert float(law.elongation_mm(raw, 0.0)) == pytest.approx(1.1636, abs=1e-15)
    # The range ends at the parabola's top P* = 2.1458 / (2 * 0.0161).
    assert PAPER.max_pressure_kpa == pytest.approx(2.1458 / 0.0322, rel=1e-14)
    assert PAPER.max_pressure_kpa == pytest.approx(66.64, abs=5e-3)
    assert law.elongation_range_mm(PAPER)[1] == pytest.approx(2.1458**2 / (4 * 0.0161))


def test_default_radius_gives_about_60_deg_at_40_kpa():
    # The paper's claim (section VI): one group at about 40 kPa bends to about 60 deg.
    alpha = math.degrees(float(forward_chain([40.0, 0.0, 0.0]).alpha_rad))
    assert alpha == pytest.approx(60.0, abs=1.0)
    # The constant term cancels in attitudes: same alpha without the zero offset.
    raw = RobotParameters(law=PressureLaw(zero_offset=False))
    assert math.degrees(float(forward_chain([40.0, 0.0, 0.0], raw).alpha_rad)) == (
        pytest.approx(alpha, abs=1e-12)
    )


@settings(deadline=None, max_examples=200)
@given(st.floats(0.0, 66.0))
def test_inverse_round_trip(pressure):
    e = law.elongation_mm(PAPER, pressure)
    assert float(law.pressure_kpa(PAPER, e)) == pytest.approx(pressure, abs=1e-9)


def test_inverse_is_flat_near_the_top_of_the_range():
    # dL'(P*) = 0: the top elongation inverts to P* itself.
    top = law.elongation_range_mm(PAPER)[1]
    assert float(law.pressure_kpa(PAPER, top)) == pytest.approx(PAPER.max_pressure_kpa, abs=1e-6)


def test_higher_degree_law_inverts_by_newton():
    cubic = PressureLaw((0.0, 2.0, -0.01, 1e-5))
    p = np.linspace(0.0, cubic.max_pressure_kpa * 0.95, 50)
    e = law.elongation_unchecked(cubic, p)
    np.testing.assert_allclose(law.pressure_kpa(cubic, e), p, atol=1e-9)


@pytest.mark.parametrize("value", [-0.5, 71.6, 1e3])
def test_inverse_outside_range_is_a_clear_error(value):
    with pytest.raises(ValueError, match=rf"elongation_mm = {value:g} is not allowed.*66.64\] kPa"):
        law.pressure_kpa(PAPER, value)


@pytest.mark.parametrize("value", [-1.0, 66.7, float("nan")])
def test_evaluate_outside_range_is_a_clear_error(value):
    with pytest.raises(ValueError, match=r"pressure_kpa = .* is not allowed"):
        law.elongation_mm(PAPER, value)


def test_invert_flags_without_clamping():
    result = law.invert(PAPER, [-1.0, 10.0, 80.0])
    assert np.isnan(result.pressure_kpa[[0, 2]]).all()
    assert result.below.tolist() == [True, False, False]
    assert result.above.tolist() == [False, False, True]


def test_fit_recovers_exact_polynomial_with_r2_one():
    p = np.linspace(0, 60, 13)
    e = 1.1636 + 2.1458 * p - 0.0161 * p**2
    fit = law.fit_law(p, e, degree=2)
    np.testing.assert_allclose(fit.law.coefficients_mm, PAPER.coefficients_mm, atol=1e-10)
    assert fit.r_squared == pytest.approx(1.0, abs=1e-14)
    assert fit.rms_mm < 1e-10
    assert fit.law.max_pressure_kpa == 60.0  # the data's span, below the top at 66.64


def test_fit_of_noisy_data_satisfies_normal_equations():
    rng = np.random.default_rng(3)
    p = np.linspace(0, 50, 40)
    e = 2.0 * p - 0.01 * p**2 + rng.normal(0, 0.5, p.size)
    fit = law.fit_law(p, e, degree=2)
    # Least squares: residuals are orthogonal to every column of the design matrix.
    for k in range(3):
        assert abs(np.sum(fit.residuals_mm * p**k)) < 1e-8 * np.sum(np.abs(p**k))
    ss_tot = np.sum((e - e.mean()) ** 2)
    assert fit.r_squared == pytest.approx(1 - np.sum(fit.residuals_mm**2) / ss_tot)
    assert 0.9 < fit.r_squared < 1.0


def test_fit_range_is_cut_at_the_polynomial_maximum():
    p = np.linspace(0, 100, 21)
    fit = law.fit_law(p, 2.1458 * p - 0.0161 * p**2, degree=2)
    assert fit.law.max_pressure_kpa == pytest.approx(66.64, abs=5e-3)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"degree": 0}, r"degree = 0 is not allowed"),
        ({"degree": 5}, r"needs at least 6"),
    ],
)
def test_fit_bad_input(kwargs, match):
    with pytest.raises(ValueError, match=match):
        law.fit_law([0, 10, 20], [0, 18, 35], **kwargs)
    with pytest.raises(ValueError, match=r"need equal counts"):
        law.fit_law([0, 10, 20], [0, 18])


def test_law_and_parameter_validation():
    with pytest.raises(ValueError, match=r"not monotonic increasing"):
        PressureLaw((0.0, 2.1458, -0.0161), 0.0, 80.0)
    with pytest.raises(ValueError, match=r"coefficients_mm"):
        PressureLaw((1.0,))
    with pytest.raises(ValueError, match=r"radius_mm = -1.0 is not allowed"):
        RobotParameters(radius_mm=-1.0)
    with pytest.raises(ValueError, match=r"fae_diameter_mm = 70"):
        RobotParameters(fae_diameter_mm=70.0)
    assert DEFAULT_PARAMETERS.radius_mm == 38.0
