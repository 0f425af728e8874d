"""A free rigid body held by a stage (``RigidBody.holds``, the paper's blocked-force fixture:
bend, then fix the plate), against equilibrium and against the same pose prescribed as a
Dirichlet path (an independent code path: ``mode = "pose"``)."""

import numpy as np
import pytest

from fea.case_stages import StageKeyError, StageSpec, body_holds, check_stages
from fea.job import Job
from fea.materials import YeohMaterial
from fea.problem import Fixed, Pressure, Problem
from fea.rigid_body import RigidBody
from fea.solve import solve
from tests.fea._core_meshes import box_region

MATERIAL = YeohMaterial(0.011, 0.0002, 0.0)
UP_THEN_DOWN = ((0.0, 0.0), (0.5, 1.0), (1.0, 0.0))


def _steps(bodies, loads=(), steps=4):
    problem = Problem(box_region(2), {"*": MATERIAL}, [Fixed("z0", (0, 1, 2))], list(loads),
                      rigid_bodies=bodies)
    sol = solve(problem, Job(steps=steps))
    assert sol.converged, sol.message
    return {round(s.load_factor, 12): s for s in sol.steps}


def test_a_held_body_keeps_its_pose_and_its_support_takes_the_released_load():
    """Free top loaded to F (t = 0.5), then held while F goes back to 0: the mesh does not
    move, so the support must supply exactly what the load no longer does, F_ext(0.5) -
    F_ext(t), at every step (equilibrium of the unchanged state)."""
    force, moment = np.array([0.004, -0.002, 0.006]), np.array([0.0, 0.001, 0.0])
    body = RigidBody("top", ("z1",), (0.5, 0.5, 1.0), "free", force_n=tuple(force),
                     moment_nmm=tuple(moment), path=UP_THEN_DOWN, holds=((0.5, 1.0),))
    steps = _steps([body], steps=3)  # 1/3 does not divide 0.5: the step must land on it
    assert 0.5 in steps
    bent = steps[0.5].extra["rigid_bodies"]["top"]
    assert not bent.held and np.linalg.norm(bent.force_n) < 1e-9
    assert np.linalg.norm(bent.translation_mm) > 1e-3  # it really moved before the hold
    for t, s in steps.items():
        if t <= 0.5:
            continue
        state = s.extra["rigid_bodies"]["top"]
        assert state.held
        assert np.allclose(state.translation_mm, bent.translation_mm, atol=1e-12)
        assert np.allclose(state.rotation, bent.rotation, atol=1e-12)
        assert np.allclose(s.u, steps[0.5].u, atol=1e-9 * np.abs(s.u).max())
        released = 1.0 - (1.0 - t) / 0.5  # the fraction of the load taken off since 0.5
        assert np.allclose(state.force_n, released * force, rtol=1e-6, atol=1e-10)
        assert np.allclose(state.moment_nmm, released * moment, rtol=1e-6, atol=1e-10)


def test_a_hold_equals_its_pose_prescribed():
    """Inflate a side face with the top free to t = 0.5, hold, inflate further: the same as
    the top prescribed (``pose``) at the bent pose throughout the second half."""
    path = ((0.0, 0.0), (0.5, 0.5), (1.0, 1.0))
    load = [Pressure("x0", 0.004, path)]
    held = _steps([RigidBody("top", ("z1",), (0.5, 0.5, 1.0), "free", holds=((0.5, 1.0),))],
                  load)
    bent = held[0.5].extra["rigid_bodies"]["top"]
    # the pose of the bent state as a prescribed pose, reached at t = 0.5 and kept
    posed_body = RigidBody("top", ("z1",), (0.5, 0.5, 1.0), "pose",
                           rotation_vector_rad=tuple(bent.rotation_vector_rad),
                           translation_mm=tuple(bent.translation_mm),
                           path=((0.0, 0.0), (0.5, 1.0), (1.0, 1.0)))
    posed = _steps([posed_body], load)
    a, b = held[1.0], posed[1.0]
    assert np.allclose(a.u, b.u, atol=1e-8 * np.abs(b.u).max())
    sa, sb = a.extra["rigid_bodies"]["top"], b.extra["rigid_bodies"]["top"]
    assert np.linalg.norm(sb.force_n) > 1e-4  # the fixture really carries a load
    assert np.allclose(sa.force_n, sb.force_n, rtol=1e-6, atol=1e-9)
    assert np.allclose(sa.moment_nmm, sb.moment_nmm, rtol=1e-6, atol=1e-9)


@pytest.mark.parametrize("body, message", [
    (RigidBody("b", ("z1",), mode="fixed", holds=((0.0, 0.5),)), "only a free body"),
    (RigidBody("b", ("z1",), holds=((0.5, 0.2),)), "disjoint intervals"),
    (RigidBody("b", ("z1",), holds=((0.0, 0.5), (0.4, 1.0))), "disjoint intervals"),
    (RigidBody("b", ("z1",), holds=((0.0, 1.5),)), "disjoint intervals"),
])
def test_bad_holds_are_rejected_naming_the_field(body, message):
    problem = Problem(box_region(1), {"*": MATERIAL}, [Fixed("z0", (2,))],
                      rigid_bodies=[body])
    with pytest.raises(ValueError, match=r"rigid_bodies\[0\].holds") as err:
        solve(problem)
    assert message in str(err.value)


class _Load:
    def __init__(self, stages):
        self.stage, self.cavity, self.volume_control = stages, [], None
        self.model_fields_set = set()


def test_consecutive_held_stages_merge_into_one_interval():
    load = _Load([StageSpec(steps=2), StageSpec(steps=1, hold=["p"]),
                  StageSpec(steps=1, hold=["p"]), StageSpec(steps=2),
                  StageSpec(steps=2, hold=["p"])])
    assert body_holds(load, "p") == ((0.25, 0.5), (0.75, 1.0))
    assert body_holds(load, "q") == ()


def test_a_stage_may_hold_only_a_free_body():
    load = _Load([StageSpec(steps=1, hold=["posed"])])
    with pytest.raises(StageKeyError) as err:
        check_stages(load, ["posed", "top"], ["top"])
    assert err.value.loc == ("load", "stage", 0, "hold", 0)
    assert "of mode 'free'" in err.value.why


def test_steps_land_on_every_stage_end():
    """A pressure path with knots at 0.3 and 0.5 (two stage ends) and 1/4 steps: both ends
    are converged steps (a stage's end state is a result the user asked for)."""
    path = ((0.0, 0.0), (0.3, 0.5), (0.5, 0.5), (1.0, 1.0))
    steps = _steps([], [Pressure("x0", 0.002, path)], steps=4)
    assert {0.3, 0.5} <= set(steps)
    assert steps[0.5].pressures_mpa["x0"] == pytest.approx(0.001, rel=1e-12)
