"""The MPa/rad core against the kPa-named conveniences, and the flag specs' conversions."""

from __future__ import annotations

import math

import numpy as np
import pytest
from pydantic import ValidationError

from model import chain, law, spec, statics
from model.parameters import DEFAULT_PARAMETERS, KPA_PER_MPA

LAW = DEFAULT_PARAMETERS.law


def test_forward_in_mpa_equals_forward_chain_in_kpa():
    p_kpa = np.array([[40.0, 0.0, 0.0], [10.0, 20.0, 30.0], [66.0, 66.0, 0.0]])
    a, b = chain.forward(p_kpa / KPA_PER_MPA), chain.forward_chain(p_kpa)
    np.testing.assert_allclose(a.alpha_rad, b.alpha_rad, rtol=1e-14)
    np.testing.assert_allclose(a.position_mm, b.position_mm, rtol=1e-14, atol=1e-12)


def test_inverse_reports_both_units():
    r = chain.inverse(0.3, 0.6, 120.0)
    np.testing.assert_allclose(r.pressures_kpa, r.pressures_mpa * 1000.0, rtol=1e-15)
    assert np.nanmax(r.pressures_mpa) < LAW.max_pressure_mpa


def test_law_in_mpa_matches_the_published_kpa_polynomial():
    # dL = 2.1458 P - 0.0161 P^2 with P in kPa (zero offset): by hand at 40 kPa
    assert float(law.elongation(LAW, 0.040)) == pytest.approx(2.1458 * 40 - 0.0161 * 1600,
                                                              rel=1e-14)
    assert float(law.pressure(LAW, 60.0)) == pytest.approx(float(law.pressure_kpa(LAW, 60.0))
                                                           / 1000.0, rel=1e-15)
    assert LAW.max_pressure_mpa == pytest.approx(2.1458 / 0.0322 / 1000.0, rel=1e-14)
    with pytest.raises(ValueError, match=r"pressure_mpa = 0.07 MPa is not allowed: must be in "
                                         r"\[0, 0.06664\] MPa"):
        law.elongation(LAW, 0.07)


def test_forward_in_mpa_refuses_kpa_sized_values_naming_mpa():
    with pytest.raises(ValueError, match=r"pressures_mpa = 40 MPa is not allowed"):
        chain.forward([40.0, 0.0, 0.0])


def test_specs_convert_kpa_and_degrees_once():
    forward = spec.ForwardFlags.model_validate({"pressures_kpa": "40, 0, 10"})
    np.testing.assert_allclose(forward.pressures_mpa, [0.04, 0.0, 0.01], rtol=1e-15)
    force = spec.ForceFlags.model_validate({"alpha_deg": 30.0, "increments_kpa": "10,10,0"})
    assert force.alpha_rad == pytest.approx(math.pi / 6, rel=1e-15)
    np.testing.assert_allclose(force.increments_mpa, [0.01, 0.01, 0.0], rtol=1e-15)


def test_the_force_alpha_range_is_the_statics_range():
    assert spec.FORCE_ALPHA_DEG.high == pytest.approx(math.degrees(statics.ALPHA_RANGE_RAD.high))
    assert spec.FORCE_ALPHA_DEG.text() == "[0, 90) deg"
    for direction in ({"increments_kpa": "1,1,0"}, {"force_n": 1.0}):
        with pytest.raises(ValidationError, match=r"must be finite, in \[0, 90\) deg"):
            spec.ForceFlags.model_validate({"alpha_deg": 95.0, **direction})


def test_spec_errors_name_their_field_for_the_edge():
    with pytest.raises(ValidationError) as info:
        spec.LengthsFlags.model_validate({"theta_deg": 0.0, "alpha_deg": 10.0,
                                          "length_mm": 1e5})
    (err,) = info.value.errors()
    assert err["loc"] == ("length_mm",) and "[0.001, 10000] mm" in err["msg"]
    assert spec.flag_aliases(spec.LengthsFlags)["length_mm"] == "--length-mm"
    with pytest.raises(ValidationError, match=r"Extra inputs"):
        spec.BenchFlags.model_validate({"size": 10_000, "sise": 1})
