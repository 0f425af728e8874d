"""The ``[[rigid_body]]`` case table: validation naming the key, the degree -> radian
conversion, and the step rows (pose, reaction, elongation from the rigid top)."""

import math

import numpy as np
import pytest

from fea.case_rigid import state_row
from fea.closed_form import YeohCoefficients
from fea.closed_form_tube import closed_tube
from fea.rigid_body import RigidBodyState
from fea.rotation import exp_map, tilt_rotation
from fea.run import build_job, build_problem, step_row
from fea.solve import solve
from tests.fea.test_capped_tube import A, B, L, _tube
from validation.cli.fea import case_from_dict as parse_case

BASE = {
    "geometry": {"kind": "mesh", "file": "tube.msh", "analysis": "axisymmetric"},
    "material": {"model": "yeoh", "c10_mpa": 0.011, "c20_mpa": 0.0002, "incompressible": True},
    "load": {"cavity": [{"boundary": "inner", "pressure_kpa": 10.0}], "steps": 4},
    "constraint": [{"boundary": "bottom", "components": ["z"]}],
}


def _case(*bodies):
    return parse_case({**BASE, "rigid_body": list(bodies)})


@pytest.mark.parametrize("body, message", [
    ({"name": "cap", "mode": "free"}, "rigid_body[0].boundaries = None is not allowed: give "
                                      "exactly one of boundary and boundaries"),
    ({"name": "cap", "boundary": "top", "boundaries": ["top"]}, "exactly one of boundary"),
    ({"name": "cap", "boundary": "top", "mode": "rotation"},
     "rigid_body[0].rotation = None is not allowed: required for mode = 'rotation'"),
    ({"name": "cap", "boundary": "top", "mode": "pose"}, "rigid_body[0].pose"),
    ({"name": "cap", "boundary": "top", "mode": "free", "pose": {"alpha_deg": 10}},
     "rigid_body[0].pose = {'alpha_deg': 10} is not allowed: only for mode = 'pose'"),
    ({"name": "cap", "boundary": "top", "mode": "fixed", "force_n": [0, 1, 0]},
     "rigid_body[0].force_n"),
    ({"name": "cap", "boundary": "top", "mode": "spin"}, "rigid_body[0].mode = 'spin'"),
    ({"name": "cap", "boundary": "top", "reference_point_mm": [0, 1]},
     "rigid_body[0].reference_point_mm"),
    ({"name": "cap", "boundary": "top", "mode": "rotation",
      "rotation": {"axis": [0, 0, 0], "angle_deg": 10}}, "rigid_body[0].rotation.axis"),
    ({"name": "cap", "boundary": "top", "mode": "pose", "pose": {"alpha_deg": 190}},
     "rigid_body[0].pose.alpha_deg = 190 is not allowed: must be <= 180"),
    ({"name": "cap", "boundary": "top", "colour": "red"},
     "rigid_body[0].colour is not allowed: unknown key"),
])
def test_bad_tables_name_the_key(body, message):
    with pytest.raises(ValueError) as err:
        _case(body)
    assert message in str(err.value)
    assert "\n" not in str(err.value)


def test_pose_and_rotation_convert_to_radians():
    case = _case(
        {"name": "a", "boundary": "top", "mode": "pose",
         "pose": {"alpha_deg": 30.0, "theta_deg": 120.0, "translation_mm": [1, 2, 3]}},
        {"name": "b", "boundaries": ["x", "y"], "mode": "rotation",
         "rotation": {"axis": [0, 0, 2], "angle_deg": -45.0}, "moment_nmm": [0, 0, 5]},
    )
    a, b = (rb.to_core() for rb in case.rigid_body)
    assert np.allclose(exp_map(np.array(a.rotation_vector_rad)),
                       tilt_rotation(math.radians(30.0), math.radians(120.0)), atol=1e-15)
    assert a.translation_mm == (1.0, 2.0, 3.0)
    assert b.boundaries == ("x", "y")
    assert np.allclose(b.rotation_vector_rad, (0.0, 0.0, -math.pi / 4))
    assert b.moment_nmm == (0.0, 0.0, 5.0)


def test_state_row_reports_tilt_and_axis_angle_in_degrees():
    R = tilt_rotation(math.radians(25.0), math.radians(-60.0))
    row = state_row(RigidBodyState(np.array([0.0, 0.0, 4.0]), R, np.zeros(3),
                                   np.array([0.0, 0.0, 64.0]), np.array([1.0, 2.0, 3.0]),
                                   np.zeros(3)))
    assert row["alpha_deg"] == pytest.approx(25.0, abs=1e-12)
    assert row["theta_deg"] == pytest.approx(-60.0, abs=1e-12)
    assert row["angle_deg"] == pytest.approx(25.0, abs=1e-12)  # a pure tilt: angle = alpha
    t = math.radians(-60.0)
    assert np.allclose(row["axis"], [-math.sin(t), math.cos(t), 0.0], atol=1e-12)


def test_rigid_top_gives_the_elongation_of_a_capped_tube():
    """End to end through the case spec: the free cap loaded by Rivlin's p pi a^2."""
    p = 0.01
    ref = closed_tube(p, YeohCoefficients(0.011, 0.0002), A, B)
    case = _case({"name": "cap", "boundary": "top", "reference_point_mm": [0, L, 0],
                  "sliding": True, "force_n": [0, ref.axial_force_n, 0]})
    region = _tube()
    solution = solve(build_problem(case, region), build_job(case, None))
    assert solution.converged, solution.message
    last = step_row(case, solution.steps[-1])
    assert last["elongation_source"] == "rigid_body:cap"
    assert last["elongation_mm"] == pytest.approx((ref.axial_stretch - 1.0) * L, rel=1e-3)
    cap = last["rigid_bodies"]["cap"]
    assert cap["translation_mm"][1] == last["elongation_mm"]
    assert cap["angle_deg"] == 0.0 and cap["alpha_deg"] == 0.0
    assert abs(cap["force_n"][1]) < 1e-6 * ref.axial_force_n
