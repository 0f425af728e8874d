"""Sensor processing against closed forms and the model's pose (an independent reference)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hardware.processing import (
    DistanceFilter,
    ForceCalibration,
    RigCalibration,
    TiltFilter,
    central_length_mm,
    estimate_gyro_bias,
    fit_force_calibration,
    tilt_from_gravity,
)
from hardware.processing.imu import STANDARD_GRAVITY_MS2 as G
from model.pose import platform_pose


def accel_for(alpha: float, theta: float) -> np.ndarray:
    """Specific force seen on the platform at rest: g * Rot^T e_z with the model's Rot."""
    _, rot = platform_pose(theta, alpha, 100.0)
    return G * rot.T @ np.array([0.0, 0.0, 1.0])


def test_gyro_bias_estimate_on_synthetic_rest_data():
    rng = np.random.default_rng(1)
    bias = np.array([0.8, -1.2, 0.05])
    sigma = 0.3
    n = 4000
    est = estimate_gyro_bias(bias + rng.normal(0, sigma, (n, 3)))
    assert np.allclose(est.bias_dps, bias, atol=5 * sigma / math.sqrt(n))
    assert np.allclose(est.std_dps, sigma, rtol=0.1)
    moving = bias + np.linspace(0, 30, n)[:, None] * np.array([1, 0, 0])
    with pytest.raises(ValueError, match="must be at rest"):
        estimate_gyro_bias(moving)
    with pytest.raises(ValueError, match=r"shape = \(5,\)"):
        estimate_gyro_bias(np.zeros(5))


@pytest.mark.parametrize("theta_deg", [0.0, 40.0, 135.0, -100.0])
@pytest.mark.parametrize("alpha_deg", [5.0, 30.0, 67.0])
def test_tilt_from_gravity_inverts_the_model_pose(alpha_deg, theta_deg):
    alpha, theta = math.radians(alpha_deg), math.radians(theta_deg)
    a, t = tilt_from_gravity(accel_for(alpha, theta) / G)
    assert a == pytest.approx(alpha, abs=1e-12)
    assert t == pytest.approx(theta, abs=1e-12)


def test_complementary_filter_step_response_is_geometric():
    """Gyro silent, accelerometer steps to alpha0: error after n steps = alpha0 (1-k)^n."""
    tau, dt, alpha0 = 0.2, 0.005, math.radians(20.0)
    f = TiltFilter(time_constant_s=tau)
    f.update((0, 0, 0), accel_for(0.0, 0.0), 0.0)
    k = dt / (tau + dt)
    for _ in range(50):  # past the start-up's growing memory: 1/n < k from n = 41 on
        f.update((0, 0, 0), accel_for(0.0, 0.0), dt)
    for n in range(1, 301):
        alpha, theta = f.update((0, 0, 0), accel_for(alpha0, 0.0), dt)
        assert alpha == pytest.approx(alpha0 * (1 - (1 - k) ** n), abs=1e-9)
    assert theta == pytest.approx(0.0, abs=1e-12)


def test_complementary_filter_ramp_with_gyro_bias_settles_at_bias_times_tau():
    """Ramp in the theta = 90 deg plane; gyro bias b: steady-state error = b * tau."""
    tau, dt, rate_dps, bias_dps = 0.3, 0.002, 10.0, 0.5
    theta = math.radians(90.0)
    f = TiltFilter(time_constant_s=tau)
    # bending toward +y: rotation about the binormal (-sin theta, cos theta, 0) = (-1, 0, 0)
    axis = np.array([-math.sin(theta), math.cos(theta), 0.0])
    alpha = math.radians(2.0)
    f.update(rate_dps * axis, accel_for(alpha, theta), 0.0)
    k = dt / (tau + dt)
    expected = 0.0
    for n in range(1, 2001):  # 4 s >> tau
        alpha += math.radians(rate_dps) * dt
        est, est_theta = f.update((rate_dps + bias_dps) * axis, accel_for(alpha, theta), dt)
        # e_n = (1-k_n)(e_(n-1) + b dt), e_0 = 0, with the start-up gain k_n = max(k, 1/(n+1));
        # once k_n = k: e_n -> b tau
        k_n = max(k, 1.0 / (n + 1))
        expected = (1 - k_n) * (expected + bias_dps * dt)
        assert math.degrees(est - alpha) == pytest.approx(expected, rel=1e-6, abs=1e-12)
    assert expected == pytest.approx(bias_dps * tau, rel=1e-5)
    assert est_theta == pytest.approx(theta, abs=1e-9)
    # without bias the ramp is tracked exactly (gyro and accelerometer agree)
    g = TiltFilter(time_constant_s=tau)
    alpha = 0.1
    g.update((0, 0, 0), accel_for(alpha, theta), 0.0)
    for _ in range(500):
        alpha += math.radians(rate_dps) * dt
        est, _ = g.update(rate_dps * axis, accel_for(alpha, theta), dt)
    assert est == pytest.approx(alpha, abs=1e-9)


def test_filter_starts_with_the_mean_of_its_first_readings():
    """Start-up: with the gyro silent, the estimate after n <= (tau + dt) / dt readings is
    their mean angle (growing memory), not the first reading decayed by (1-k)^n; after it the
    gain is k again."""
    tau, dt = 0.5, 0.005
    k = dt / (tau + dt)
    rng = np.random.default_rng(3)
    angles = math.radians(0.1) * rng.standard_normal(300)  # signed, in the theta = 0 plane

    def reading(a: float):
        return accel_for(abs(a), 0.0 if a >= 0 else math.pi)

    f = TiltFilter(time_constant_s=tau)
    f.update((0, 0, 0), reading(angles[0]), 0.0)
    signed = angles[0]
    for n in range(2, angles.size + 1):
        alpha, theta = f.update((0, 0, 0), reading(angles[n - 1]), dt)
        estimate = alpha * math.cos(theta)
        if 1.0 / n >= k:
            assert estimate == pytest.approx(np.mean(angles[:n]), abs=1e-12)
        else:
            signed = (1 - k) * signed + k * angles[n - 1]
            assert estimate == pytest.approx(signed, abs=1e-12)
        if 1.0 / n >= k and 1.0 / (n + 1) < k:
            signed = estimate  # the mean at the end of the start-up
    # rejected (shock) readings do not count: a fresh filter after one shock is still at n = 2
    g = TiltFilter(time_constant_s=tau)
    g.update((0, 0, 0), accel_for(0.0, 0.0), 0.0)
    g.update((0, 0, 0), (0.0, 0.0, 3 * G), dt)
    alpha, _ = g.update((0, 0, 0), accel_for(0.002, 0.0), dt)
    assert alpha == pytest.approx(0.001, abs=1e-12)
    g.reset()
    assert g.readings == 0 and g.u is None


def test_filter_rejects_shocks_and_corrects_tilted_mount():
    f = TiltFilter(time_constant_s=0.1)
    f.update((0, 0, 0), accel_for(0.3, 1.0), 0.0)
    alpha, _ = f.update((0, 0, 0), (0.0, 0.0, 3 * G), 0.01)  # 3 g shock: ignored
    assert alpha == pytest.approx(0.3, abs=1e-12)
    mount = accel_for(math.radians(4.0), math.radians(200.0))  # sensor mounted 4 deg off
    cal = RigCalibration().with_rest_data(
        np.zeros((50, 3)) + 0.01 * np.random.default_rng(0).normal(size=(50, 3)),
        np.tile(mount, (50, 1)),
    )
    proc = cal.processor()
    alpha_deg, *_ = proc.process(0, (0, 0, 0), mount, 100.0, (0, 0, 0))
    assert alpha_deg == pytest.approx(0.0, abs=1e-9)
    with pytest.raises(ValueError, match="time_constant_s = 0"):
        TiltFilter(time_constant_s=0)


@pytest.mark.parametrize("alpha_deg", [0.0, 10.0, 45.0, 70.0])
def test_central_length_from_ray_to_base_plane(alpha_deg):
    """Ray from the platform centre along -normal to z = 0, built from model.pose."""
    alpha, theta, length = math.radians(alpha_deg), math.radians(30.0), 120.0
    pos, rot = platform_pose(theta, alpha, length)
    normal = rot @ np.array([0.0, 0.0, 1.0])
    distance = pos[2] / normal[2]  # |p - s n| with (p - s n)_z = 0
    assert central_length_mm(distance + 7.0, alpha, offset_mm=7.0) == pytest.approx(length)
    with pytest.raises(ValueError, match="alpha_rad = 2"):
        central_length_mm(100.0, 2.0)


def test_distance_filter_rejects_dropouts_and_relocks_on_real_moves():
    f = DistanceFilter(min_mm=20, max_mm=400, max_jump_mm=10, window=5, relock=4)
    truth = [100, 101, 100, 0, 102, 400.5, 101, 350, 100, float("nan"), 99]
    out = [f.update(d) for d in truth]
    assert out == [100, 101, 100, 100, 102, 102, 101, 101, 100, 100, 99]
    assert f.rejected == 4
    moved = [f.update(d) for d in (160, 161, 160, 162, 161)]
    assert moved[:3] == [99, 99, 99]  # rejected until 4 agreeing readings relock
    assert moved[3:] == [162, 161]
    assert math.isnan(DistanceFilter().update(0.0))
    failed = DistanceFilter(max_hold=3)
    out = [failed.update(d) for d in (100, *([float("nan")] * 5))]
    assert out[:4] == [100, 100, 100, 100]  # drop-outs bridged ...
    assert all(math.isnan(v) for v in out[4:])  # ... a failed sensor is not


def test_force_calibration_recovers_known_polynomial():
    raw = np.linspace(100, 60000, 25)
    coeffs = (-0.4, 2.5e-4, 3.0e-9, -1.0e-14)
    loads = np.polynomial.polynomial.polyval(raw, coeffs)
    cal = fit_force_calibration(raw, loads, degree=3)
    assert np.allclose(cal.coefficients, coeffs, rtol=1e-6, atol=1e-9)
    assert cal.r_squared == pytest.approx(1.0, abs=1e-12)
    rng = np.random.default_rng(3)
    noisy = fit_force_calibration(raw, loads + rng.normal(0, 0.05, raw.size), degree=3)
    assert 0.99 < noisy.r_squared < 1.0
    assert noisy.rmse_n == pytest.approx(0.05, rel=0.5)
    linear = fit_force_calibration(raw, loads, degree=1)
    assert linear.r_squared < cal.r_squared
    assert ForceCalibration.from_dict(cal.to_dict()) == cal
    assert cal.apply(30000.0) == pytest.approx(np.polynomial.polynomial.polyval(3e4, coeffs))
    with pytest.raises(ValueError, match="degree = 4"):
        fit_force_calibration(raw, loads, degree=4)
    with pytest.raises(ValueError, match="distinct raw_counts = 2"):
        fit_force_calibration([1, 1, 2], [0, 0, 1], degree=2)


def test_rig_calibration_json_round_trip_and_validation():
    raw = np.array([0, 1000, 2000, 3000.0])
    cal = RigCalibration(
        gyro_bias_dps=(0.1, 0.2, 0.3),
        level_reference=(0.0, 0.0, 1.0),
        distance_offset_mm=4.5,
        force=(fit_force_calibration(raw, raw * 0.002, 1), None, None),
    )
    assert RigCalibration.from_json(cal.to_json()) == cal
    with pytest.raises(ValueError, match="bogus"):
        RigCalibration.from_dict({**cal.to_dict(), "bogus": 1})
    with pytest.raises(ValueError, match="time_constant_s = -1"):
        RigCalibration.from_dict({**cal.to_dict(), "tilt_time_constant_s": -1})


def test_step_metrics_of_a_first_order_lag():
    from hardware.processing.step import step_metrics

    tau = 0.05
    t = np.linspace(0, 0.5, 50001)
    up = step_metrics(t, 10 + 20 * (1 - np.exp(-t / tau)), 10, 30)
    assert up["rise_time_s"] == pytest.approx(tau * math.log(9), rel=1e-4)
    assert up["settling_time_s"] == pytest.approx(tau * math.log(50), rel=1e-3)
    assert up["overshoot_percent"] == pytest.approx(0.0, abs=1e-9)
    down = step_metrics(t, 30 - 20 * (1 - np.exp(-t / tau)), 30, 10)  # direction-free
    assert down["rise_time_s"] == pytest.approx(up["rise_time_s"], rel=1e-9)
    # second order, zeta = 0.5: overshoot exp(-pi zeta / sqrt(1 - zeta^2)) = 16.3 %
    zeta, wn = 0.5, 40.0
    wd = wn * math.sqrt(1 - zeta**2)
    y = 1 - np.exp(-zeta * wn * t) * (np.cos(wd * t) + zeta / math.sqrt(1 - zeta**2)
                                      * np.sin(wd * t))
    assert step_metrics(t, y, 0, 1)["overshoot_percent"] == pytest.approx(
        100 * math.exp(-math.pi * zeta / math.sqrt(1 - zeta**2)), rel=1e-4)
    with pytest.raises(ValueError, match="step y0 = y1 = 1"):
        step_metrics(t, y, 1, 1)
