"""The simulated rig's response table made from robot FEA steps (validation.report.fea_table).

References: the model's own pose of a constant-curvature bend (``model.pose``) for the central
length, and the model's forward chain for synthetic FEA steps whose answers are known.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from model.chain import forward_chain
from model.parameters import DEFAULT_PARAMETERS
from model.pose import platform_pose
from validation.report import fea_table, rig_source
from validation.report.fea_source import FeaResult

REST_MM = 75.0


@pytest.mark.parametrize(("theta", "alpha", "length"), [
    (0.3, 0.0, 75.0), (-1.0, 0.2, 80.0), (2.0, 0.9, 101.0), (-2.5, 1.4, 120.0)])
def test_central_length_inverts_the_models_platform_position(theta, alpha, length):
    c, _ = platform_pose(theta, alpha, length)
    assert fea_table.central_length_mm(c, alpha) == pytest.approx(length, rel=1e-12)


def _step(p_groups, scale=1.0):
    """A robot step as `pasoro fea run` writes it, posed by the model (alpha scaled)."""
    r = forward_chain(np.array(p_groups, dtype=float), DEFAULT_PARAMETERS)
    alpha = float(r.alpha_rad) * scale
    theta = float(r.theta_rad) if r.theta_defined else 0.0
    c, rot = platform_pose(theta, alpha, float(r.length_mm))
    body = {"alpha_deg": math.degrees(alpha), "theta_deg": math.degrees(theta),
            "reference_point_mm": c.tolist(), "rotation_matrix": rot.tolist(),
            "translation_mm": (c - [0.0, 0.0, REST_MM]).tolist()}
    pressure = {f"cavity_E{g}_L{k}": float(p_groups[g - 1]) for g in (1, 2, 3) if p_groups[g - 1]
                for k in (1, 2, 3)}
    return {"pressure_kpa": pressure, "rigid_bodies": {"platform_moving": body}}, r


def _result(name, triples, scale=1.0):
    return FeaResult(name, "cached", summary={"steps": [_step(p, scale)[0] for p in triples]})


def test_rows_are_the_steps_pose_with_the_rest_state_added():
    triples = [(5.0, 0, 0), (10.0, 0, 0), (10.0, 10.0, 0)]
    table = fea_table.fea_table({"robot_one_group": _result("robot_one_group", triples[:2]),
                                 "robot_two_groups": _result("robot_two_groups", triples[1:])})
    assert table.cases == ["robot_one_group", "robot_two_groups"]
    assert table.rows[0] == pytest.approx([0, 0, 0, 0, 0, REST_MM, 0, 0, 0])
    assert len(table.rows) == 4  # (10, 0, 0) once
    for row, p in zip(table.rows[1:], triples, strict=True):
        _, r = _step(p)
        assert row[:3] == pytest.approx(list(p))
        assert row[3] == pytest.approx(math.degrees(float(r.alpha_rad)), abs=1e-9)
        assert row[5] == pytest.approx(float(r.length_mm), rel=1e-9)
    assert fea_table.fea_table({"robot_one_group": FeaResult("robot_one_group", "failed")}) \
        is None


def test_only_covered_protocols_run_and_the_rest_are_named():
    one = _result("robot_one_group", [(p, 0, 0) for p in np.arange(5.0, 36.0, 5.0)])
    table = fea_table.fea_table({"robot_one_group": one})
    kept, left = fea_table.covered_plans(table, rig_source.SIMULATED_PLANS)
    assert [(p, plan["max_kpa"]) for p, plan in kept] == [("single-sweep", 30.0)]
    assert any("reached 30 of 40 kPa" in why for why in left)
    assert any(why.startswith("double-sweep") for why in left)
    assert sum("held at" in why for why in left) == 3  # the three holds


def test_simulated_rig_answers_with_the_fea_not_the_model(tmp_path):
    """A run on the simulator through the FEA table reads the table's alpha (here 0.75 of
    the model's), within the IMU's noise and the platform's settling."""
    triples = [(p, 0, 0) for p in (10.0, 20.0, 30.0)]
    fea = {"robot_one_group": _result("robot_one_group", triples, scale=0.75)}
    runs, provenance = rig_source.simulated_runs(tmp_path, DEFAULT_PARAMETERS, fea=fea)
    assert "robot FEA (robot_one_group)" in provenance and "double-sweep" in provenance
    assert [r.protocol for r in runs] == ["single-sweep", "blocked-force", "blocked-force"]
    assert all(r.source == "simulated_rig" for r in runs)
    from hardware.simulator.response import TableResponse

    table = TableResponse.from_csv(tmp_path / "response_table.csv")
    x, alpha, _ = rig_source.bending_points(runs[0])["one group"]
    for p, a in zip(x, alpha, strict=True):
        if p < 0.5:  # the measured mean of a 0 kPa point; the IMU is not calibrated here
            assert abs(a) < 0.5
            continue
        # the plant at the recorded pressure (the last row's answer beyond 30 kPa)
        plant = math.degrees(table.evaluate((p, 0.0, 0.0)).alpha_rad)
        model = math.degrees(float(forward_chain(np.array([p, 0, 0]), DEFAULT_PARAMETERS)
                                   .alpha_rad))
        assert a == pytest.approx(plant, abs=0.3), (p, a, plant)
        assert abs(a - model) > 3.0

    # the blocked force at the table's fixtures: F1 = sum dP_i (pi D^2/4) cos(alpha), eq. (20)
    area = math.pi * DEFAULT_PARAMETERS.fae_diameter_mm**2 / 4
    for run, want_alpha in zip(runs[1:], rig_source.SIMULATED_FIXTURE_DEG, strict=True):
        series = rig_source.blocked_force_points(run)
        assert len(series) == 3
        for name, (fixture_alpha, inc, force) in series.items():
            assert fixture_alpha == pytest.approx(want_alpha, abs=0.5)
            groups = 1 + name.count(",") - 1 if "groups" in name else 1
            closed = groups * inc / 1000 * area * math.cos(math.radians(fixture_alpha))
            # the simulated sensors' cubic calibration is off by up to 0.7 N each above 5 N
            assert force == pytest.approx(closed, abs=0.9 * groups), name


def test_simulated_force_calibration_reads_the_sensor_law():
    from hardware.simulator.sensors import ForceSensor

    sensor = ForceSensor(np.random.default_rng(1))
    cal = rig_source.simulated_force_calibration()
    loads = np.linspace(0.0, rig_source.CALIBRATION_MAX_N, 41)
    read = np.array([cal.force[0].apply(sensor.expected_raw(f)) for f in loads])
    error = np.abs(read - loads)
    # a cubic in raw counts on a saturating law: 1.02 N at 1 N, 0.1-0.6 N above 5 N
    assert error.max() < 1.1
    assert error[loads >= 5.0].max() < 0.7
    assert cal.force[0].r_squared > 0.99 and cal.force[0].rmse_n < 0.4  # fit: 0.9967, 0.37 N
