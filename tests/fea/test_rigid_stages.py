"""Multi-stage loads (``[[load.stage]]`` -> piecewise-linear load paths): a platform posed
first and loaded after reaches the state of the one-ramp solve (hyperelasticity is path
independent), and the stage ends are states of their own."""

import numpy as np
import pytest

from fea.case_stages import body_path, pressure_path, stage_steps
from fea.job import Job
from fea.load_path import check_path, scale
from fea.materials import YeohMaterial
from fea.problem import Fixed, Pressure, Problem
from fea.rigid_body import RigidBody
from fea.solve import solve
from tests.fea._core_meshes import box_region
from validation.cli.fea import case_from_dict

MATERIAL = YeohMaterial(0.011, 0.0002, 0.0)


def test_scale_interpolates_the_knots():
    path = ((0.0, 0.0), (0.25, 1.0), (1.0, 0.5))
    assert [scale(path, t) for t in (0.0, 0.125, 0.25, 0.625, 1.0)] == [0.0, 0.5, 1.0, 0.75, 0.5]
    assert scale(None, 0.3) == 0.3
    for bad in (((0.0, 0.0),), ((0.0, 0.0), (0.5, 1.0)), ((0.0, 0.0), (0.6, 1), (0.5, 1), (1, 1))):
        with pytest.raises(ValueError, match="rising from 0 to 1"):
            check_path(bad, "loads[0].path")


def _problem(body_path_, pressure_path_):
    body = RigidBody("top", ("z1",), (0.5, 0.5, 1.0), "pose",
                     rotation_vector_rad=(np.deg2rad(15.0), 0.0, 0.0), path=body_path_)
    return Problem(box_region(2), {"*": MATERIAL}, [Fixed("z0", (0, 1, 2))],
                   [Pressure("x0", 0.004, pressure_path_)], rigid_bodies=[body])


def test_pose_then_load_reaches_the_one_ramp_state():
    direct = solve(_problem(None, None), Job(steps=4))
    staged = solve(_problem(((0.0, 0.0), (0.5, 1.0), (1.0, 1.0)),
                            ((0.0, 0.0), (0.5, 0.0), (1.0, 1.0))), Job(steps=4))
    assert direct.converged and staged.converged
    assert np.allclose(staged.steps[-1].u, direct.steps[-1].u, atol=1e-8)
    mid = next(s for s in staged.steps if abs(s.load_factor - 0.5) < 1e-12)
    assert mid.pressures_mpa["x0"] == 0.0
    R = mid.extra["rigid_bodies"]["top"].rotation
    assert np.allclose(R[:, 2], [0.0, -np.sin(np.deg2rad(15.0)), np.cos(np.deg2rad(15.0))])
    # the fixture's moment changes once the pressure acts
    m_mid = mid.extra["rigid_bodies"]["top"].moment_nmm
    m_end = staged.steps[-1].extra["rigid_bodies"]["top"].moment_nmm
    assert np.linalg.norm(m_end - m_mid) > 1e-3 * np.linalg.norm(m_mid)


BASE = {
    "geometry": {"kind": "mesh", "file": "robot.msh", "analysis": "3d"},
    "material": {"model": "yeoh", "c10_mpa": 0.011, "incompressible": True},
    "load": {"cavity": [{"boundary": "c1", "pressure_kpa": 30.0},
                        {"boundary": "c2", "pressure_kpa": 40.0}]},
    "constraint": [{"boundary": "base"}],
    "rigid_body": [{"name": "platform_moving", "boundary": "top", "mode": "pose",
                    "pose": {"alpha_deg": 15.0, "theta_deg": 0.0}}],
}


def _case(stages, **load):
    data = {**BASE, "load": {**BASE["load"], "stage": stages, **load}}
    return case_from_dict(data)


def test_stage_tables_become_paths():
    case = _case([{"steps": 2, "rigid_body": {"platform_moving": 1.0}},
                  {"steps": 3, "pressure_kpa": {"c1": 10.0}},
                  {"steps": 5, "pressure_kpa": {"c1": 30.0, "c2": 40.0}}])
    assert stage_steps(case.load) == 10
    assert body_path(case.load, "platform_moving") == (
        (0.0, 0.0), (0.2, 1.0), (0.5, 1.0), (1.0, 1.0))
    peak, path = pressure_path(case.load, "c1")
    assert peak == pytest.approx(0.030)
    assert [scale(path, t) * peak * 1000 for t in (0.2, 0.5, 1.0)] == pytest.approx(
        [0.0, 10.0, 30.0])
    peak2, path2 = pressure_path(case.load, "c2")
    assert [scale(path2, t) * peak2 * 1000 for t in (0.5, 0.75, 1.0)] == pytest.approx(
        [0.0, 20.0, 40.0])


@pytest.mark.parametrize("stages, extra, message", [
    ([{"pressure_kpa": {"c9": 1.0}}], {}, "load.stage[0].pressure_kpa.c9 = 1.0 is not allowed"),
    ([{"rigid_body": {"nobody": 1.0}}], {}, "load.stage[0].rigid_body.nobody"),
    ([{"pressure_kpa": {"c1": 20.0}}], {}, "load.cavity[0].pressure_kpa = 30.0 is not allowed"),
    ([{"steps": 2}], {"steps": 5}, "load.steps = 5 is not allowed"),
    ([{"rigid_body": {"platform_moving": 1.5}}], {}, "load.stage[0].rigid_body.platform_moving"),
    ([{"steps": 0}], {}, "load.stage[0].steps"),
])
def test_bad_stages_name_the_key(stages, extra, message):
    with pytest.raises(ValueError) as err:
        _case(stages, **extra)
    assert message in str(err.value)


def test_a_prescribed_body_may_not_return_to_rest():
    body = RigidBody("top", ("z1",), (0.5, 0.5, 1.0), "pose",
                     rotation_vector_rad=(0.1, 0.0, 0.0),
                     path=((0.0, 0.0), (0.5, 1.0), (1.0, 0.0)))
    problem = Problem(box_region(1), {"*": MATERIAL}, [Fixed("z0", (0, 1, 2))],
                      rigid_bodies=[body])
    with pytest.raises(ValueError, match=r"rigid_bodies\[0\]\.path = .* must not end at 0"):
        solve(problem)
