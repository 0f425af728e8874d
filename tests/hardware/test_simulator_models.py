"""Simulator parts against closed forms: valves, sensors, response tables, fault specs."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hardware.simulator.faults import parse_fault_spec
from hardware.simulator.pneumatics import PneumaticChannel
from hardware.simulator.response import ModelResponse, TableResponse
from hardware.simulator.sensors import ForceSensor, Ultrasonic, beam_distance_mm


@pytest.mark.parametrize("steps", [1, 7, 1000])
def test_valve_step_response_is_first_order_whatever_the_step(steps):
    ch = PneumaticChannel(tau_valve_s=0.05, full_scale_kpa=100.0, gain=0.97)
    ch.vent_open = False
    ch.duty = 0.4
    for _ in range(steps):
        ch.advance(0.1 / steps)
    assert ch.pressure_kpa == pytest.approx(0.97 * 40.0 * (1 - math.exp(-0.1 / 0.05)), rel=1e-12)


def test_vent_against_a_stuck_valve_settles_at_the_divider_pressure():
    ch = PneumaticChannel(tau_valve_s=0.05, tau_vent_s=0.02, full_scale_kpa=100.0)
    ch.stuck_open = True
    ch.vent_open = True
    ch.advance(5.0)
    assert ch.pressure_kpa == pytest.approx(100.0 * 0.02 / (0.02 + 0.05), rel=1e-9)


def test_force_sensor_nonlinearity_and_hysteresis():
    fs = ForceSensor(np.random.default_rng(0), f_half_n=5.0, hysteresis_n=0.5, noise_counts=0.0)
    up = [fs.read(f) for f in np.linspace(0, 10, 101)]
    down = [fs.read(f) for f in np.linspace(10, 0, 101)][::-1]
    # Loading branch: the play operator lags by the half-width h: F_eff = F - h.
    assert up[60] == round(4095 * 5.5 / (5.5 + 5.0))
    assert down[60] == round(4095 * 6.5 / (6.5 + 5.0))  # unloading branch: F + h
    assert all(d >= u for u, d in zip(up, down, strict=True))
    # Nonlinear: equal load steps give shrinking count steps.
    assert (up[30] - up[20]) > (up[100] - up[90])


def test_ultrasonic_resolution_and_dropout_rate():
    us = Ultrasonic(np.random.default_rng(1), resolution_mm=3.0, dropout=0.05, period_s=0.02)
    readings = [us.read(0.02 * k, 100.4) for k in range(4000)]
    values = [r for r in readings if r is not None]
    assert set(values) <= {96.0, 99.0, 102.0, 105.0}
    assert np.mean(values) == pytest.approx(100.4, abs=0.3)  # noise dithers the 3 mm steps
    assert sum(r is None for r in readings) / 4000 == pytest.approx(0.05, abs=0.012)


def test_beam_distance_geometry():
    assert beam_distance_mm(75.0, 0.0) == pytest.approx(75.0)
    a = math.radians(40)
    assert beam_distance_mm(100.0, a) == pytest.approx(100.0 * math.sin(a) / a / math.cos(a))


def _write_table(path, rows, forces=True):
    cols = "p0_kpa,p1_kpa,p2_kpa,alpha_deg,theta_deg,length_mm" + (
        ",f0_n,f1_n,f2_n" if forces else ""
    )
    path.write_text(cols + "\n" + "\n".join(",".join(str(v) for v in r) for r in rows) + "\n")
    return path


def test_table_interpolation_reproduces_a_linear_response(tmp_path):
    grid = [0.0, 20.0, 40.0]
    rows = []
    for p0 in grid:
        for p1 in grid:
            for p2 in grid:
                # alpha along theta = 0 only, linear in the pressures (so the bending vector
                # is linear too) -> linear interpolation must be exact.
                rows.append(
                    (
                        p0,
                        p1,
                        p2,
                        0.5 * p0 + 0.25 * p1,
                        0.0,
                        75 + p0 + p1 + p2,
                        p0 / 10,
                        p1 / 10,
                        p2 / 10,
                    )
                )
    table = TableResponse.from_csv(_write_table(tmp_path / "t.csv", rows))
    r = table.evaluate((13.0, 31.0, 7.0))
    assert math.degrees(r.alpha_rad) == pytest.approx(0.5 * 13 + 0.25 * 31, rel=1e-9)
    assert r.length_mm == pytest.approx(75 + 51, rel=1e-9)
    assert r.forces_n == pytest.approx((1.3, 3.1, 0.7))
    far = table.evaluate((80.0, 0.0, 0.0))  # outside the hull: nearest row (40, 0, 0)
    assert math.degrees(far.alpha_rad) == pytest.approx(20.0)


def test_table_interpolates_the_bending_vector_not_theta(tmp_path):
    rows = [(0, 0, 0, 30.0, 170.0, 80), (10, 0, 0, 30.0, -170.0, 80)]
    r = TableResponse.from_csv(_write_table(tmp_path / "t.csv", rows, forces=False)).evaluate(
        (5, 0, 0)
    )
    assert abs(math.degrees(r.theta_rad)) == pytest.approx(180.0)
    assert math.degrees(r.alpha_rad) == pytest.approx(30.0 * math.cos(math.radians(10)))


def test_table_errors_name_the_problem(tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("p0_kpa,p1_kpa,alpha_deg,theta_deg,length_mm\n0,0,0,0,75\n")
    with pytest.raises(ValueError, match=r"missing column.*p2_kpa"):
        TableResponse.from_csv(bad)
    _write_table(bad, [(0, 0, 0, "x", 0, 75)], forces=False)
    with pytest.raises(ValueError, match="line 2: alpha_deg = 'x' is not a number"):
        TableResponse.from_csv(bad)
    with pytest.raises(ValueError, match="no such file"):
        TableResponse.from_csv(tmp_path / "none.csv")


def test_model_response_matches_the_closed_form_one_group_angle():
    """One group at 40 kPa: alpha = 2 dL / (3 R) (model/parameters.py derivation)."""
    dl = 2.1458 * 40 - 0.0161 * 40**2
    r = ModelResponse().evaluate((40.0, 0.0, 0.0))
    assert r.alpha_rad == pytest.approx(2 * dl / (3 * 38.0), rel=1e-9)


def test_fault_spec_parses_the_documented_example():
    plan = parse_fault_spec(
        "corrupt=0.001,drop=0.001,stall=2.0@5s,disconnect@10s,sensor=distance@3s,stuck=1@4"
    )
    assert (plan.corrupt, plan.drop) == (0.001, 0.001)
    assert plan.stalls == [(5.0, 2.0)] and plan.disconnects == [(10.0, 0.5)]
    assert plan.sensors == [(3.0, "distance")] and plan.stuck == [(4.0, 1)]
    assert [e[1] for e in plan.timed_events()] == ["sensor", "stuck", "stall", "disconnect"]


@pytest.mark.parametrize(
    ("spec", "match"),
    [
        ("drop=2", "probability must be in"),
        ("sensor=lidar@1s", "sensor must be one of"),
        ("stall=0@1s", "stall duration"),
        ("explode@3s", "use corrupt=P"),
    ],
)
def test_fault_spec_errors(spec, match):
    with pytest.raises(ValueError, match=match):
        parse_fault_spec(spec)
