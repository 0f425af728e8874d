"""Bad input drawn from strategies: every one gives a ValueError naming the field and range.

Library level (field names); the CLI's flag-level messages are in ``test_cli.py``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from model.chain import forward_chain, inverse_chain
from model.kinematics import attitude_from_lengths, lengths_from_attitude
from model.law import fit_law
from model.parameters import DEFAULT_PARAMETERS, PressureLaw, RobotParameters

TOP_KPA = DEFAULT_PARAMETERS.law.max_pressure_kpa
in_range = st.floats(0.0, TOP_KPA)
fast = settings(deadline=None, max_examples=60)


@fast
@given(st.lists(in_range, min_size=0, max_size=8).filter(lambda v: len(v) != 3))
def test_wrong_count_of_pressures(values):
    with pytest.raises(ValueError, match=r"pressures_kpa with shape .* need shape \(\.\.\., 3\)"):
        forward_chain(values)


@fast
@given(st.lists(in_range, min_size=3, max_size=3), st.integers(0, 2),
       st.sampled_from([math.nan, math.inf, -math.inf]))
def test_non_finite_pressure(values, where, bad):
    values[where] = bad
    with pytest.raises(ValueError, match=r"pressures_kpa = (nan|inf|-inf) is not allowed: "
                                         r"must be a finite number"):
        forward_chain(values)


@fast
@given(st.lists(in_range, min_size=3, max_size=3), st.integers(0, 2),
       st.one_of(st.floats(-1e6, -1e-9), st.floats(TOP_KPA + 1e-6, 1e6)))
def test_pressure_outside_the_law(values, where, bad):
    values[where] = bad
    with pytest.raises(ValueError, match=r"pressures_kpa = .* kPa is not allowed: must be in "
                                         r"\[0, 66\.64\] kPa"):
        forward_chain(values)


@fast
@given(st.one_of(st.floats(-1e6, 0.0), st.sampled_from([math.nan, math.inf])))
def test_bad_radius_in_parameters_and_kinematics(radius):
    with pytest.raises(ValueError, match=r"radius_mm = .* is not allowed: must be a finite "
                                         r"number > 0"):
        RobotParameters(radius_mm=radius)
    with pytest.raises(ValueError, match=r"radius_mm = .* is not allowed"):
        attitude_from_lengths([90.0, 95.0, 100.0], radius)
    with pytest.raises(ValueError, match=r"radius_mm = .* is not allowed"):
        lengths_from_attitude(0.1, 0.2, 100.0, radius)


@fast
@given(st.sampled_from(["fae_rest_length_mm", "fae_diameter_mm"]),
       st.one_of(st.floats(-1e6, 0.0), st.just(math.nan), st.just(-math.inf)))
def test_bad_lengths_in_parameters(name, value):
    with pytest.raises(ValueError, match=rf"{name} = .* is not allowed: must be a finite"):
        RobotParameters(**{name: value})


@fast
@given(st.floats(-math.pi, math.pi), st.floats(-1e3, -1e-9))
def test_negative_alpha_in_inverse_chain(theta, alpha):
    with pytest.raises(ValueError, match=r"alpha_rad = .* is not allowed: must be >= 0"):
        inverse_chain(theta, alpha, 100.0)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"law": "paper"}, r"law = 'paper' is not allowed: must be a PressureLaw"),
        ({"law": (1.1636, 2.1458, -0.0161)}, r"law = \(1.1636.* must be a PressureLaw"),
        ({"faus_per_fae": True}, r"faus_per_fae = True is not allowed: integer in \[1, 20\]"),
        ({"faus_per_fae": 3.0}, r"faus_per_fae = 3.0 is not allowed"),
        ({"faus_per_fae": 0}, r"faus_per_fae = 0 is not allowed"),
        ({"radius_mm": True}, r"radius_mm = True is not allowed"),
        ({"radius_mm": "38"}, r"radius_mm = '38' is not allowed"),
    ],
)
def test_parameter_types(kwargs, message):
    with pytest.raises(ValueError, match=message):
        RobotParameters(**kwargs)


def test_numpy_integer_faus_are_accepted_as_int():
    params = RobotParameters(faus_per_fae=np.int64(4))
    assert params.faus_per_fae == 4 and type(params.faus_per_fae) is int


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"zero_offset": "no"}, r"zero_offset = 'no' is not allowed: must be True or False"),
        ({"zero_offset": 0}, r"zero_offset = 0 is not allowed: must be True or False"),
        ({"coefficients_mm": (1.0, "x", 2.0)},
         r"coefficients_mm\[1\] = 'x' is not allowed: must be a real number"),
        ({"coefficients_mm": (1.0, None)}, r"coefficients_mm\[1\] = None is not allowed"),
        ({"coefficients_mm": "123"}, r"coefficients_mm = '123' is not allowed: need a sequence"),
        ({"coefficients_mm": 2.0}, r"coefficients_mm = 2.0 is not allowed: need a sequence"),
        ({"coefficients_mm": (0.0, True)}, r"coefficients_mm\[1\] = True is not allowed"),
        ({"coefficients_mm": (0.0, 1.0, math.nan)}, r"need at least 2 finite coefficients"),
        ({"min_pressure_kpa": "0"}, r"min_pressure_kpa = '0' is not allowed"),
        ({"max_pressure_kpa": "50"}, r"max_pressure_kpa = '50' is not allowed"),
    ],
)
def test_law_types(kwargs, message):
    with pytest.raises(ValueError, match=message):
        PressureLaw(**kwargs)


def test_law_accepts_numpy_values():
    the_law = PressureLaw(coefficients_mm=np.array([0.0, 2.0]), zero_offset=np.True_,
                          max_pressure_kpa=np.float64(50.0))
    assert the_law.coefficients_mm == (0.0, 2.0) and the_law.zero_offset is True
    assert type(the_law.max_pressure_kpa) is float


@fast
@given(st.integers(-5, 0) | st.integers(7, 50))
def test_bad_fit_degree(degree):
    p = np.linspace(0, 40, 9)
    with pytest.raises(ValueError, match=r"degree = .* is not allowed: integer in \[1, 6\]"):
        fit_law(p, 2 * p, degree)
