"""Prescribed rigid bodies against the equivalent Dirichlet constraints (independent code
paths: ``fea.constraints``), and bad bodies rejected naming the field before any work."""

import numpy as np
import pytest

from fea.job import Job
from fea.materials import YeohMaterial
from fea.problem import Fixed, Pressure, Problem, Rotation
from fea.rigid_body import RigidBody
from fea.solve import solve
from tests.fea._core_meshes import box_region

MATERIAL = YeohMaterial(0.011, 0.0002, 0.0)


def _solve(constraints, bodies, loads):
    problem = Problem(box_region(2), {"*": MATERIAL}, constraints, loads, rigid_bodies=bodies)
    sol = solve(problem, Job(steps=3))
    assert sol.converged, sol.message
    return sol.steps[-1]


def test_fixed_body_equals_a_clamped_face():
    load = [Pressure("x0", 0.003)]
    clamped = _solve([Fixed("z0", (0, 1, 2))], [], load)
    body = _solve([], [RigidBody("base", ("z0",), (0.0, 0.0, 0.0), "fixed")], load)
    assert np.allclose(body.u, clamped.u, atol=1e-9 * np.abs(clamped.u).max())
    state = body.extra["rigid_bodies"]["base"]
    assert np.allclose(state.force_n, clamped.reactions["z0"][:3], rtol=1e-6, atol=1e-12)
    # Fixed reports the moment about the origin, the body about its reference point (0)
    assert np.allclose(state.moment_nmm, clamped.reactions["z0"][3:], rtol=1e-6, atol=1e-12)


def test_pose_body_equals_a_rotation_constraint():
    """A 20 degree rotation of the top face about a point; the base clamped."""
    axis, point, angle = (1.0, 0.0, 0.0), (0.5, 0.5, 1.0), np.deg2rad(20.0)
    rotated = _solve([Fixed("z0", (0, 1, 2)), Rotation("z1", axis, point, angle)], [], [])
    body = RigidBody("top", ("z1",), point, "pose",
                     rotation_vector_rad=tuple(angle * np.asarray(axis)))
    posed = _solve([Fixed("z0", (0, 1, 2))], [body], [])
    assert np.allclose(posed.u, rotated.u, atol=1e-9)
    state = posed.extra["rigid_bodies"]["top"]
    assert np.allclose(state.force_n, rotated.reactions["z1"][:3], rtol=1e-6, atol=1e-10)
    assert np.allclose(state.moment_nmm, rotated.reactions["z1"][3:], rtol=1e-6, atol=1e-10)
    assert np.linalg.norm(state.moment_nmm) > 1e-4  # a real bending moment, not zero


def test_rotation_mode_leaves_the_translation_free():
    """Prescribed rotation with a free translation: the body settles where the axial force
    vanishes, so its reaction force is zero and the moment is carried alone."""
    body = RigidBody("top", ("z1",), (0.5, 0.5, 1.0), "rotation",
                     rotation_vector_rad=(0.0, np.deg2rad(15.0), 0.0))
    last = _solve([Fixed("z0", (0, 1, 2))], [body], [])
    state = last.extra["rigid_bodies"]["top"]
    assert np.linalg.norm(state.force_n) < 1e-7 * np.linalg.norm(state.moment_nmm)
    assert abs(state.moment_nmm[1]) > 1e-4
    assert np.allclose(state.rotation[:, 2], [np.sin(np.deg2rad(15.0)), 0.0,
                                              np.cos(np.deg2rad(15.0))], atol=1e-14)


@pytest.mark.parametrize("body, message", [
    (RigidBody("b", ("nope",)), "rigid_bodies[0].boundaries = ['nope'] is not allowed"),
    (RigidBody("b", ()), "rigid_bodies[0].boundaries = () is not allowed"),
    (RigidBody("b", ("z1",), mode="glide"), "rigid_bodies[0].mode = 'glide'"),
    (RigidBody("b", ("z1",), (0.0, np.nan, 0.0)), "rigid_bodies[0].reference_point_mm"),
    (RigidBody("b", ("z0",)), "also prescribed by a constraint"),
])
def test_bad_bodies_are_rejected_naming_the_field(body, message):
    problem = Problem(box_region(1), {"*": MATERIAL}, [Fixed("z0", (2,))],
                      rigid_bodies=[body])
    with pytest.raises(ValueError) as err:
        solve(problem)
    assert message in str(err.value)


def test_two_dimensional_bodies_reject_out_of_plane_motion():
    region = box_region(1, dim=2, analysis="plane_strain")
    body = RigidBody("b", ("y1",), mode="pose", rotation_vector_rad=(0.1, 0.0, 0.0))
    with pytest.raises(ValueError, match=r"rigid_bodies\[0\].rotation_vector_rad"):
        solve(Problem(region, {"*": MATERIAL}, [Fixed("y0", (0, 1))], rigid_bodies=[body]))


def test_symmetric_solver_layout_gives_the_full_layout_answer():
    """A free body under a force, no follower load or moment (the tangent is symmetric):
    PARDISO assembles straight into its symmetric upper triangle (``reduce_output``); SuperLU
    takes the full tangent. Same converged state, same Newton iterations."""
    from fea.linear_solver import pardiso_available

    if not pardiso_available():
        pytest.skip("PARDISO is not available on this platform")
    body = RigidBody("top", ("z1",), (0.5, 0.5, 1.0), "free", force_n=(0.002, 0.0, 0.004))
    out = {}
    for kind in ("pardiso", "superlu"):
        problem = Problem(box_region(2), {"*": MATERIAL}, [Fixed("z0", (0, 1, 2))],
                          rigid_bodies=[body])
        sol = solve(problem, Job(steps=2, linear_solver=kind))
        assert sol.converged, sol.message
        out[kind] = sol
    assert out["pardiso"].linear_solver == "pardiso (symmetric indefinite)"
    assert np.allclose(out["pardiso"].steps[-1].u, out["superlu"].steps[-1].u, atol=1e-9)
    assert out["pardiso"].newton_iterations_total == out["superlu"].newton_iterations_total
    state = out["pardiso"].steps[-1].extra["rigid_bodies"]["top"]
    assert np.linalg.norm(state.force_n) < 1e-9 and np.linalg.norm(state.moment_nmm) < 1e-9


def test_pose_with_a_stiff_embedded_wire_applies_the_motion_whole():
    """A 10 degree pose of the top face with a steel helix embedded (E = 2e5 MPa in
    silicone): the full step's linearised rotation of the wire raises the residual from ~0,
    so a line search that scaled the prescribed increment applied 1/64 of it per iteration
    and stalled. It equals the same rotation as a Dirichlet constraint."""
    from fea.embedded import Reinforcement
    from tests.fea.test_embedded import _helix

    region = box_region(3)
    region.lines = {"coil": _helix(1.5, 30, True)}
    wire = [Reinforcement("coil", 0.785, 2.0e5)]
    axis, point, angle = (1.0, 0.0, 0.0), (0.5, 0.5, 1.0), np.deg2rad(10.0)
    body = RigidBody("top", ("z1",), point, "pose",
                     rotation_vector_rad=tuple(angle * np.asarray(axis)))
    soft = {"*": YeohMaterial(0.011, 0.0002, 1e-5)}
    posed = solve(Problem(region, soft, [Fixed("z0", (0, 1, 2))], [], rigid_bodies=[body],
                          reinforcements=wire), Job(steps=2))
    assert posed.converged, posed.message
    assert max(st.newton_iterations for st in posed.steps) <= 8
    rotated = solve(Problem(region, soft, [Fixed("z0", (0, 1, 2)),
                                           Rotation("z1", axis, point, angle)], [],
                            reinforcements=wire), Job(steps=2))
    assert rotated.converged, rotated.message
    assert np.allclose(posed.steps[-1].u, rotated.steps[-1].u, atol=1e-8)
