"""The simulated blocked-force fixture (hardware.simulator.fixture), against eq. (20)'s
closed form F_1i = dP_i (pi D^2 / 4) cos(alpha) and the free response it wraps."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hardware.protocol import messages as m
from hardware.simulator.fixture import FixtureResponse
from hardware.simulator.response import ModelResponse
from hardware.simulator.virtual_rig import VirtualRig
from model.parameters import DEFAULT_PARAMETERS
from tests.hardware.test_firmware import heartbeat_every

AREA_MM2 = math.pi * DEFAULT_PARAMETERS.fae_diameter_mm**2 / 4


def test_plate_moves_freely_until_the_base_then_holds_and_reads_eq_20():
    free = ModelResponse()
    fx = FixtureResponse(free, (12.0, 0.0, 0.0))
    on_the_way = fx.evaluate((6.0, 0.0, 0.0))
    assert on_the_way.alpha_rad == pytest.approx(free.evaluate((6.0, 0, 0)).alpha_rad)
    assert on_the_way.forces_n == (0.0, 0.0, 0.0) and fx.fixed is None
    fx.evaluate((11.7, 0.2, 0.0))  # within 0.5 kPa of the base on every channel: fixed
    at_base = free.evaluate((12.0, 0.0, 0.0))
    assert fx.fixed_alpha_deg == pytest.approx(math.degrees(at_base.alpha_rad))
    r = fx.evaluate((27.0, 20.0, 5.0))
    assert (r.alpha_rad, r.theta_rad, r.length_mm) == pytest.approx(
        (at_base.alpha_rad, at_base.theta_rad, at_base.length_mm))
    dp_mpa = np.array([15.0, 20.0, 5.0]) / 1000.0
    assert r.forces_n == pytest.approx(dp_mpa * AREA_MM2 * math.cos(at_base.alpha_rad),
                                       rel=1e-12)
    # below the base a thin-film sensor reads no pull; the plate stays fixed
    below = fx.evaluate((0.0, 0.0, 0.0))
    assert below.forces_n == (0.0, 0.0, 0.0) and below.alpha_rad == at_base.alpha_rad


@pytest.mark.parametrize(("base", "match"), [
    ((0.0, 0.0, 0.2), "at least one pressure > 0.5 kPa"),
    ((-1.0, 5.0, 0.0), "three finite pressures >= 0 kPa"),
    ((5.0, 5.0), "three finite pressures"),
])
def test_bad_base_is_refused_naming_the_parameter(base, match):
    with pytest.raises(ValueError, match=r"fixture_base_kpa = .*" + match):
        FixtureResponse(ModelResponse(), base)


def test_device_streams_the_fixture_forces_through_its_sensors():
    """On the virtual clock: bend with group 1, then add 20 kPa on groups 1 and 2; the force
    sensors' counts follow the sensor law of eq. (20)'s forces."""
    fx = FixtureResponse(ModelResponse(), (10.0, 0.0, 0.0))
    rig = VirtualRig(response=fx, seed=3)
    rig.send(m.Hello())
    rig.send(m.SetPressure((10.0, 0.0, 0.0)))
    rig.run(1.5, heartbeat_every(0.1))
    assert fx.fixed is not None
    rig.send(m.SetPressure((30.0, 20.0, 0.0)))
    frames = rig.run(2.0, heartbeat_every(0.1))
    samples = rig.of_type(m.Sample, frames)[-50:]
    raw = np.mean([s.force_raw for s in samples], axis=0)
    sensor = rig.hal.force_sensors[0]
    expected = np.array([20.0, 20.0, 0.0]) / 1000 * AREA_MM2 * math.cos(fx.fixed.alpha_rad)
    want = [sensor.expected_raw(f) for f in expected]
    # hysteresis (0.1 N play) and 2-count noise: within 2 % of full scale
    assert raw == pytest.approx(want, abs=0.02 * sensor.full_scale)
    assert raw[0] > 0.5 * sensor.full_scale and raw[2] < 0.02 * sensor.full_scale
