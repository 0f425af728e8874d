"""Automatic stabilization (viscous pseudo-forces): its tangent against finite differences,
the calibration of its damping factor, a stabilized-then-polished step against the plain
equilibrium and the plane-strain closed form, and the retry of a failed step."""

from __future__ import annotations

import numpy as np
import pytest

from fea import Fixed, Job, Pressure, Problem, solve
from fea.closed_form import YeohCoefficients, inner_stretch
from fea.materials import YeohMaterial
from fea.newton import NewtonSolver
from fea.stabilization import Stabilization, add_diagonal, diagonal_positions, lumped_mass
from tests.fea._core_meshes import ring_region

C10, C20 = 0.011, 0.0002
A, B = 5.0, 10.0
P = 0.008  # MPa


def _ring(**job) -> tuple[Problem, Job]:
    region = ring_region(A, B, 2, 4, "plane_strain")
    problem = Problem(region, {"*": YeohMaterial(C10, C20)},
                      [Fixed("x0", (0,)), Fixed("y0", (1,))], [Pressure("inner", P)])
    return problem, Job(linear_solver="superlu", **job)


def _inner_stretch(solver: NewtonSolver, x: np.ndarray) -> float:
    """Mean radial stretch of the inner boundary's nodes (plane strain, quarter ring)."""
    basis = solver.system.basis_u
    ix, iy = basis.split_indices()
    X = basis.doflocs[:, ix]
    on = np.isclose(np.hypot(*X), A)
    return float(np.mean(np.hypot(X[0, on] + x[ix[on]], X[1, on] + x[iy[on]])) / A)


def test_lumped_mass_sums_to_the_volume_per_component_share():
    problem, job = _ring(stabilize=2e-4)
    solver = NewtonSolver(problem, job)
    m = lumped_mass(solver.system.basis_u)
    area = np.pi * (B**2 - A**2) / 4
    assert np.all(m > 0)
    # sum_a phi_a^2 < (sum_a phi_a)^2 = 1 pointwise: the diagonal sums to less than the area
    # per component, and to more than a tenth of it for P2 triangles (1/6 at a vertex ...)
    assert 0.1 * 2 * area < m.sum() < 2 * area


def test_calibrated_damping_dissipates_the_fraction_of_the_first_steps_work():
    stab = Stabilization(mass=np.array([1.0, 2.0, 0.0]), fraction=2e-4)
    dx = np.array([0.5, -0.25, 7.0])  # the massless dof carries no viscous force
    stab.calibrate(dx, work=3.0, dt=0.25)
    stab.start(np.zeros(3), 0.25)
    assert stab.dissipated(dx) == pytest.approx(2e-4 * 3.0, rel=1e-12)
    assert stab.force(dx)[2] == 0.0


def test_stabilized_tangent_matches_finite_differences():
    problem, job = _ring(stabilize=2e-4)
    solver = NewtonSolver(problem, job)
    s = solver.system
    first = solver.step(np.zeros(s.n), 0.3)
    assert first.converged
    solver.stab.c = 5.0  # a damping large against the structure's stiffness
    solver.stab.start(first.x, 0.2)
    rng = np.random.default_rng(4)
    x = first.x.copy()
    x[s.free_dofs] += 1e-3 * rng.standard_normal(s.free_dofs.size)
    ev = solver._evaluate(x, 0.5, True)
    solver._solver_for(ev)
    K = solver.ff.matrix(ev.data)
    K = add_diagonal(K, solver.stab.diagonal()[s.free_dofs], *diagonal_positions(K))
    v = np.zeros(s.n)
    v[s.free_dofs] = rng.standard_normal(s.free_dofs.size)
    h = 1e-6
    fd = (solver._evaluate(x + h * v, 0.5, False).residual
          - solver._evaluate(x - h * v, 0.5, False).residual)[s.free_dofs] / (2 * h)
    kv = K @ v[s.free_dofs]
    assert np.linalg.norm(fd - kv) <= 1e-6 * np.linalg.norm(kv)
    # the viscous part is a real share of it, so a misplaced diagonal would fail above
    visc = solver.stab.diagonal()[s.free_dofs] * v[s.free_dofs]
    assert np.linalg.norm(visc) > 0.1 * np.linalg.norm(kv)


def test_stabilized_then_polished_step_is_the_plain_equilibrium():
    problem, job = _ring(stabilize=2e-4)
    solver = NewtonSolver(problem, job)
    s = solver.system
    first = solver.step(np.zeros(s.n), 0.5)
    solver.stab.calibrate(first.x, solver._step_work(first.x[: s.n_u], first.evaluation), 0.5)
    assert solver.stab.ready
    stabilized = solver._stabilized_step(first.x, 0.5, 1.0)
    plain = solver.step(first.x, 1.0)
    assert stabilized.converged and plain.converged
    info = stabilized.stabilization
    assert info["polished"] and 0.0 < info["dissipated_energy_ratio"] < 1e-2
    assert _inner_stretch(solver, stabilized.x) == pytest.approx(
        _inner_stretch(solver, plain.x), rel=1e-9)
    exact = inner_stretch("cylinder", P, YeohCoefficients(C10, C20, 0.0), A, B)
    assert _inner_stretch(solver, stabilized.x) == pytest.approx(exact, rel=2e-3)


def test_a_failed_step_is_retried_stabilized_and_reported(monkeypatch):
    problem, job = _ring(stabilize=2e-4, steps=4)
    plain_step = NewtonSolver.step

    def failing_step(self, x_start, t, base=None, max_iterations=None):
        # the plain Newton of the step to t = 0.5 fails, as at a fold's snap
        if abs(t - 0.5) < 1e-12 and not self.stab.active and max_iterations is None:
            out = plain_step(self, x_start, t, base, 1)
            out.converged, out.reason = False, "no convergence (test)"
            return out
        return plain_step(self, x_start, t, base, max_iterations)

    monkeypatch.setattr(NewtonSolver, "step", failing_step)
    sol = solve(problem, job)
    assert sol.converged
    flagged = [st for st in sol.steps if "stabilization" in st.extra]
    assert flagged and flagged[0].load_factor == pytest.approx(0.5)
    assert all(st.extra["stabilization"]["polished"] for st in flagged)
    assert "stabilized" in sol.message
    # the plain steps before it carry no viscous force
    assert "stabilization" not in sol.steps[0].extra


def test_a_failed_stabilized_step_is_retried_with_raised_damping(monkeypatch):
    problem, job = _ring(stabilize=2e-4)
    solver = NewtonSolver(problem, job)
    s = solver.system
    first = solver.step(np.zeros(s.n), 0.5)
    solver.stab.calibrate(first.x, solver._step_work(first.x[: s.n_u], first.evaluation), 0.5)
    plain_step = NewtonSolver.step
    tries = []

    def weak_damping_fails(self, x_start, t, base=None, max_iterations=None):
        if self.stab.active:
            tries.append(self.stab.c / self.stab.c0)
            if self.stab.c < 50 * self.stab.c0:  # fails at x1 and x10, converges at x100
                out = plain_step(self, x_start, t, base, 1)
                out.converged, out.reason = False, "inverted element (test)"
                return out
        return plain_step(self, x_start, t, base, max_iterations)

    monkeypatch.setattr(NewtonSolver, "step", weak_damping_fails)
    out = solver._stabilized_step(first.x, 0.5, 1.0)
    assert tries == pytest.approx([1.0, 10.0, 100.0])
    assert out.converged and out.stabilization["damping_factor"] == pytest.approx(100.0)
    assert out.stabilization["polished"]
    # the failed tries' iterations are counted
    assert out.iterations >= 2 + out.stabilization["stabilized_iterations"]
    # with every raise failing, the step fails, says so, and the damping is reset
    def stabilized_fails(self, x_start, t, base=None, max_iterations=None):
        out = plain_step(self, x_start, t, base, 1 if self.stab.active else max_iterations)
        if self.stab.active:
            out.converged, out.reason = False, "inverted element (test)"
        return out

    solver.stab.c = solver.stab.c0
    monkeypatch.setattr(NewtonSolver, "step", stabilized_fails)
    failed = solver._stabilized_step(first.x, 0.5, 1.0)
    assert not failed.converged and "damping up to x100" in failed.reason
    assert solver.stab.c == solver.stab.c0


@pytest.mark.parametrize("value", [-1e-3, 0.5])
def test_stabilize_out_of_range_is_refused(value):
    with pytest.raises(ValueError, match=f"stabilize = {value!r} is not allowed"):
        Job(stabilize=value)
