"""Newton-Raphson with a backtracking line search and adaptive load stepping.

Load stepping: the load factor t goes from 0 to 1 (pressures, prescribed displacements and
rotations, and the volume-control target all ramp with t). The first increment is
``1/steps``; a failed step is retried from the last converged state with half the increment,
down to ``1/steps / 2^MAX_CUTS`` (then the solve stops); after an easy step
(<= ``EASY_ITERATIONS`` iterations) the increment grows by ``GROWTH`` but never beyond
``1/steps`` (so ``steps`` is also the minimum number of reported steps). The predictor
extrapolates the last four converged states (``extrapolate``; a failed predicted step is
retried from the last converged state).

Convergence is relative, never absolute (all must hold):

* force: EITHER the force residual on the free displacement dofs ``||R_u|| <= tol * scale``,
  with ``scale`` the largest of ``||f_ext||`` (the step's pressure load), ``||R_c||`` (the
  reactions at constrained dofs, for displacement-driven steps) and a round-off floor
  ``FORCE_FLOOR * mu_min * L^(dim-1)`` (the SOFTEST material's small-strain shear modulus,
  L = volume^(1/dim); 2D: per unit thickness) that only matters for (nearly) stress-free
  states such as a rigid rotation, where the other two vanish; OR the energy criterion
  ``|du_k . (R_u(x_k) - R_u(x_k-1))| <= tol^2 * E_ref``: the work of the k-th correction (its
  squared energy norm, ~ du K du) against the step's energy scale ``E_ref``, the largest of
  the corrections' works and ``|du_step . f_int|`` (the step's increment against the
  internal forces: the load's work scale, whatever the predictor). The force test alone
  cannot pass when a stiff part (steel, E/mu ~ 1e7) sits in silicone: the stiff part's stress
  round-off is ~ eps E |F| per point whatever its actual stress (F = I + Grad u is rounded
  to eps), i.e. a force noise of ~1e-8 of a few-kPa cavity load (the FAU with its coil
  stalled at 1.05e-8 for 25 iterations); that noise sits in stiff dofs, where it is weighted
  by 1/E in the energy norm, so the energy criterion sees the converged state;
* mixed u/p: ``||r_p|| <= tol * ||m||`` (volumetric-strain residual, m_i = integral psi_i);
* volume control: ``|V_target - V| <= tol * V_target``;
* the prescribed displacements are reached.

Line search: the full Newton step is accepted if the merit (sum of the squared scaled
residuals) decreases, or if the slope along the step, ``dx . R`` on the free dofs, at least
halved (a stiff part that rotates rigidly raises the residual norm of a good full step by
orders of magnitude through the linearised rotation's stretch); else the step is halved (at
most ``LINE_SEARCH_CUTS`` times) and the best trial that decreased the merit is taken. Any
iterate with J <= 0 at a quadrature point is rejected (the step is halved); a step that cannot
avoid it fails with that reason.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from fea.constraints import reactions
from fea.linear_solver import DirectSolver, LinearSolverError, choose_solver, is_symmetric
from fea.problem import Problem, Rotation, Solution, StepResult
from fea.rigid import make_system
from fea.system import Evaluation

MAX_CUTS = 8
EASY_ITERATIONS = 4
GROWTH = 1.5
LINE_SEARCH_CUTS = 6
DIVERGENCE = 1e10
FORCE_FLOOR = 1e-6


@dataclass
class Timings:
    assembly_s: float = 0.0
    residual_s: float = 0.0
    linear_solve_s: float = 0.0
    setup_s: float = 0.0
    linear_analysis_s: float = 0.0
    factorizations: int = 0

    def as_dict(self) -> dict[str, float]:
        """Wall times of the whole solve (s). assembly_s: residual + tangent evaluations;
        residual_s: residual-only evaluations (line search); linear_solve_s: numerical
        factorizations and solves; linear_analysis_s: the one-off symbolic analysis (not in
        linear_solve_s); setup_s: bases, pattern, constraints."""
        return {
            "setup_s": self.setup_s,
            "assembly_s": self.assembly_s,
            "residual_s": self.residual_s,
            "linear_solve_s": self.linear_solve_s,
            "linear_analysis_s": self.linear_analysis_s,
            "factorizations": float(self.factorizations),
        }


@dataclass
class StepOutcome:
    converged: bool
    x: np.ndarray
    evaluation: Evaluation | None
    iterations: int
    norms: list[float]
    reason: str = ""
    first_dx: np.ndarray | None = None  # the first Newton correction (initial slope)


class NewtonSolver:
    """Drives the load stepping of one Problem on its System."""

    def __init__(self, problem: Problem, progress: bool) -> None:
        t0 = time.perf_counter()
        self.problem = problem
        kind = choose_solver(problem.linear_solver)
        self.system = make_system(problem)
        self.system.keep_surface_data = True  # for the symmetry test of the first tangent
        self.kind = kind
        self.solver: DirectSolver | None = None
        self.progress = progress
        self.timings = Timings()
        self.timings.setup_s = time.perf_counter() - t0
        s = self.system
        self.ff = None
        self.fc = s.pattern.block(s.free_map, s.con_map)
        self.con = s.dirichlet.dofs
        w = s.cell.weight.sum(axis=1)
        volume = float(w.sum())
        # the softest material's modulus: a volume mean is dominated by a steel coil (2 % of
        # the volume raised the floor 1e4-fold above the cavity load, loosening the test)
        mu = float(2.0 * s.mf.c10.min())
        # force ~ stress * area; plane strain: per unit thickness, area ~ L
        area = np.sqrt(volume) if s.analysis == "plane_strain" else volume ** (2.0 / 3.0)
        self.force_floor = FORCE_FLOOR * mu * area

    # -- linear algebra --------------------------------------------------------------------
    def _solver_for(self, ev: Evaluation) -> DirectSolver:
        """Create the solver on the first tangent: symmetric mode if the tangent is.

        The cell terms are symmetric by construction; the surface terms (load stiffness,
        volume-control border) are tested alone, relative to their own size, so that a stiff
        coil cannot hide an unsymmetric pressure term.
        """
        if self.solver is None:
            s = self.system
            symmetric = True
            if ev.surface_data is not None:
                surface = s.pattern.block(s.free_map, s.free_map).matrix(ev.surface_data)
                symmetric = is_symmetric(surface)
            s.keep_surface_data = False
            upper = symmetric and self.kind == "pardiso"
            self.ff = s.pattern.block(s.free_map, s.free_map, upper=upper)
            if upper and not self._prescribed_motion():
                # assemble straight into the solver's upper triangle from now on (the full
                # tangent is only needed for K_fc dc, i.e. nonzero prescribed displacements)
                s.reduce_output(self.ff.target(), self.ff.select.size)
                self.ff.direct = True
                ev.data = self.ff.target_data(ev.data)
            self.solver = DirectSolver(self.kind, symmetric)
        return self.solver

    def _prescribed_motion(self) -> bool:
        """Any nonzero prescribed displacement or a rotation (needs the full tangent)."""
        d = self.system.dirichlet
        return any(isinstance(c, Rotation) for c in self.problem.constraints) or bool(
            np.any(d.values(1.0)))

    def _linear_solve(self, ev: Evaluation, rhs: np.ndarray) -> np.ndarray:
        t0 = time.perf_counter()
        solver = self._solver_for(ev)
        before = solver.analysis_s
        solver.factorize(self.ff.matrix(ev.data))
        dx = solver.solve(rhs)
        analysis = solver.analysis_s - before
        self.timings.linear_analysis_s += analysis
        self.timings.linear_solve_s += time.perf_counter() - t0 - analysis
        self.timings.factorizations += 1
        return dx

    # -- scaled residual -------------------------------------------------------------------
    def _norms(self, ev: Evaluation, x: np.ndarray, t: float) -> tuple[float, list[float]]:
        """(merit, [force, volumetric, volume] relative residuals)."""
        s = self.system
        r = ev.residual
        free_u = s.free[: s.n_u]
        r_u = r[: s.n_u][free_u]
        reaction = np.linalg.norm(r[self.con]) if self.con.size else 0.0
        scale = max(ev.external_norm, reaction, self.force_floor)
        parts = [np.linalg.norm(r_u) / scale]
        if s.mixed:
            parts.append(np.linalg.norm(r[s.n_u : s.n_u + s.n_p]) / np.linalg.norm(s.p_volume))
        if s.vc is not None:
            parts.append(abs(r[-1]) / s.ramp.target(t))
        return float(sum(v * v for v in parts)), [float(v) for v in parts]

    def _evaluate(self, x: np.ndarray, t: float, tangent: bool) -> Evaluation:
        t0 = time.perf_counter()
        ev = self.system.evaluate(x, t, tangent)
        dt = time.perf_counter() - t0
        if tangent:
            self.timings.assembly_s += dt
        else:
            self.timings.residual_s += dt
        return ev

    # -- one load step ---------------------------------------------------------------------
    def step(self, x_start: np.ndarray, t: float, base: np.ndarray | None = None) -> StepOutcome:
        """Newton iterations at load factor t from the predictor x_start (``base``: the last
        converged state, for the energy scale of the step; default x_start)."""
        p = self.problem
        s = self.system
        x = x_start.copy()
        u_base = (x_start if base is None else base)[: s.n_u]
        target_c = s.dirichlet.values(t)
        ev = self._evaluate(x, t, True)
        if not ev.min_det_f > 0:
            return StepOutcome(False, x, None, 0, [], self._inverted(ev))
        norms: list[float] = []
        merit, parts = self._norms(ev, x, t)
        merit0 = merit
        reference = None  # merit after the first iteration, for divergence detection
        energy_ref = 0.0  # largest |dx_u . R_u| of this step's iterations (energy criterion)
        first_dx = None
        for it in range(1, p.max_newton_iterations + 1):
            dc = target_c - x[self.con]
            rhs = -ev.residual[s.free_dofs]
            if self.con.size and np.any(dc):
                rhs -= self.fc.matrix(ev.data) @ dc
            try:
                dxf = self._linear_solve(ev, rhs)
            except LinearSolverError as err:
                return StepOutcome(False, x, ev, it, norms, f"linear solver failure: {err}")
            dx = np.zeros(s.n)
            dx[s.free_dofs] = dxf
            dx[self.con] = dc
            first_dx = dx if it == 1 else first_dx
            # skip the tangent of a trial that the quadratic rate predicts to be converged
            likely_done = 10.0 * merit < p.tolerance or predicted_converged(
                [np.sqrt(merit0), *norms], p.tolerance)
            slope = float(dxf @ ev.residual[s.free_dofs])
            trial, trial_ev, reason = self._line_search(x, dx, t, merit, not likely_done, slope)
            if trial is None:
                return StepOutcome(False, x, ev, it, norms, reason)
            energy = self._correction_energy(trial - x, trial_ev, ev)
            x, ev = trial, trial_ev
            energy_ref = max(energy_ref, energy, self._step_work(x[: s.n_u] - u_base, ev))
            energy_done = 0.0 < energy <= p.tolerance**2 * energy_ref
            merit, parts = self._norms(ev, x, t)
            norms.append(float(np.sqrt(merit)))
            done = (parts[0] <= p.tolerance or energy_done) and all(
                v <= p.tolerance for v in parts[1:])
            done = done and not np.any(target_c - x[self.con])
            if done:
                return StepOutcome(True, x, ev, it, norms, first_dx=first_dx)
            reference = merit if reference is None else reference
            if not np.isfinite(merit) or merit > DIVERGENCE * max(reference, 1e-300):
                return StepOutcome(False, x, ev, it, norms, "diverged (residual grew)")
            if ev.data is None:
                ev = self._evaluate(x, t, True)
        return StepOutcome(
            False, x, ev, p.max_newton_iterations, norms,
            f"no convergence in {p.max_newton_iterations} Newton iterations "
            f"(relative residuals {', '.join(f'{v:.2e}' for v in parts)})",
        )

    def _correction_energy(self, dx: np.ndarray, new: Evaluation, old: Evaluation) -> float:
        """|du . (R_u(new) - R_u(old))| on all u dofs: the secant work of one correction
        (~ du . K du, the squared energy norm of the error it removed)."""
        n_u = self.system.n_u
        return abs(float(dx[:n_u] @ (new.residual[:n_u] - old.residual[:n_u])))

    def _step_work(self, du: np.ndarray, ev: Evaluation) -> float:
        """|du . f_int| with f_int = R_u + f_ext (on free dofs the load, on constrained ones
        the reactions): the work scale of the whole load step du, for the energy criterion."""
        n_u = self.system.n_u
        return abs(float(du @ (ev.residual[:n_u] + ev.external)))

    def _line_search(
        self, x: np.ndarray, dx: np.ndarray, t: float, merit: float, tangent: bool,
        slope: float,
    ) -> tuple[np.ndarray | None, Evaluation | None, str]:
        """Backtracking on the merit; returns (x, evaluation, failure reason).

        The full step is also accepted when the merit grew but the directional derivative
        along the step, dx . R, shrank to half (``slope`` at the start): a stiff part's
        linearised rotation raises the residual norm a lot while the step is good.
        """
        free = self.system.free_dofs
        alpha = 1.0
        best: tuple[float, np.ndarray, Evaluation] | None = None
        inverted = None
        for k in range(LINE_SEARCH_CUTS + 1):
            trial = x + alpha * dx
            ev = self._evaluate(trial, t, tangent=tangent and k == 0)
            if ev.min_det_f > 0 and np.isfinite(ev.residual).all():
                m, _ = self._norms(ev, trial, t)
                if k == 0 and (m < merit or merit == 0.0 or abs(
                        dx[free] @ ev.residual[free]) <= 0.5 * abs(slope)):
                    return trial, ev, ""
                if best is None or m < best[0]:
                    best = (m, trial, ev)
                if m < merit:
                    break
            elif ev.min_det_f <= 0:
                inverted = ev
            alpha *= 0.5
        if best is not None and (best[0] < merit or inverted is None):
            m, trial, ev = best
            return trial, ev, ""
        if inverted is not None:
            return None, None, self._inverted(inverted)
        return None, None, "NaN in the residual"

    def _inverted(self, ev: Evaluation) -> str:
        return (
            f"inverted element: J = {ev.min_det_f:.3g} <= 0 in element {ev.worst_element} "
            "(load step too large or mesh too distorted)"
        )

    # -- load stepping ---------------------------------------------------------------------
    def run(self, on_step: Callable[[StepResult], None] | None) -> Solution:
        p = self.problem
        s = self.system
        t_wall = time.perf_counter()
        x = np.zeros(s.n)
        t = 0.0
        history = [(0.0, x)]  # the last four converged (load factor, state), for the predictor
        slope0 = None  # dx/dt at t = 0: the first step's first (linear) correction / its t
        dt_max = 1.0 / p.steps
        dt = dt_max
        dt_min = dt_max / 2**MAX_CUTS
        steps: list[StepResult] = []
        message = "converged"
        total_iterations = 0
        bar = _Progress(self.progress, s.n)
        try:
            while t < 1.0 - 1e-12:
                t_new = min(1.0, t + dt)
                if 1.0 - t_new < 1e-9:
                    t_new = 1.0
                x_pred = extrapolate(history, t_new, slope0)
                out = self.step(x_pred, t_new, x)
                if not out.converged and len(history) > 1:
                    # the extrapolated predictor can be worse than the last state: retry it
                    total_iterations += out.iterations
                    out = self.step(x, t_new)
                total_iterations += out.iterations
                if out.converged:
                    if len(history) == 1 and out.first_dx is not None:
                        slope0 = out.first_dx / t_new
                    history = [*history[-3:], (t_new, out.x)]
                    x, t = out.x, t_new
                    result = self._step_result(out, t)
                    steps.append(result)
                    bar.update(t, len(steps), out.iterations, self.timings, total_iterations)
                    if on_step is not None:
                        on_step(result)
                    if out.iterations <= EASY_ITERATIONS:
                        dt = min(dt_max, dt * GROWTH)
                else:
                    dt *= 0.5
                    if dt < dt_min * (1 - 1e-12):
                        message = (
                            f"max step cuts ({MAX_CUTS}) reached at load factor {t:.6g} "
                            f"(trying {t_new:.6g}): {out.reason}"
                        )
                        break
        finally:
            bar.close()
            if self.solver is not None:
                self.solver.release()
        converged = bool(steps) and t >= 1.0 - 1e-12 and message == "converged"
        if not steps and message == "converged":
            message = "no step converged"
        return Solution(
            problem=p,
            basis_u=s.basis_u,
            basis_p=s.basis_p,
            steps=steps,
            converged=converged,
            message=message,
            linear_solver=self.solver.description if self.solver else self.kind,
            dofs=s.n,
            wall_s=time.perf_counter() - t_wall + self.timings.setup_s,
            timings=self.timings.as_dict(),
            newton_iterations_total=total_iterations,
        )

    def _step_result(self, out: StepOutcome, t: float) -> StepResult:
        s = self.system
        x = out.x
        u = x[: s.basis_u.N].copy()
        ev = out.evaluation
        return StepResult(
            load_factor=t,
            pressures_mpa=s.pressures(t, x),
            newton_iterations=out.iterations,
            residual_norms=out.norms,
            cavity_volumes_mm3=dict(ev.volumes),
            reactions=reactions(
                s.region, s.basis_u, self.problem.constraints, ev.residual[: s.n_u], u
            ),
            u=u,
            p=x[s.n_u : s.n_u + s.n_p].copy() if s.mixed else None,
            rigid_bodies=dict(ev.rigid_bodies),
        )


class _Progress:
    """Rich progress bar on stderr over the load factor (silent if disabled)."""

    def __init__(self, enabled: bool, dofs: int) -> None:
        self._bar = None
        if not enabled:
            return
        from rich.console import Console
        from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

        self._bar = Progress(
            TextColumn("solve {task.fields[dofs]} DOFs"),
            BarColumn(bar_width=12),
            TextColumn("t={task.completed:.3f} step {task.fields[step]} ({task.fields[it]} it)"),
            TextColumn("{task.fields[rate]} {task.fields[per_it]}"),
            TimeElapsedColumn(),
            console=Console(file=sys.stderr),
            transient=False,
        )
        self._bar.start()
        self._t0 = time.perf_counter()
        self._task = self._bar.add_task("solve", total=1.0, dofs=dofs, step=0, it=0, rate="",
                                        per_it="")

    def update(self, t: float, step: int, iterations: int, timings: Timings,
               total_iterations: int) -> None:
        if self._bar is None:
            return
        rate = step / max(time.perf_counter() - self._t0, 1e-9)
        n = max(total_iterations, 1)
        per_it = (f"asm {(timings.assembly_s + timings.residual_s) / n:.2f} "
                  f"lin {timings.linear_solve_s / n:.2f} s/it")
        self._bar.update(self._task, completed=t, step=step, it=iterations,
                         rate=f"{rate:.1f} step/s", per_it=per_it)

    def close(self) -> None:
        if self._bar is not None:
            self._bar.stop()


def predicted_converged(norms: list[float], tol: float) -> bool:
    """Whether the next residual norm, from the quadratic rate r_k+1 = C r_k^2 with C fitted
    to the last two norms, is below tol / 10. A wrong guess costs one tangent evaluation
    after the trial (the tangent is then assembled at the accepted iterate); a right one saves
    the tangent at the converged state (5-step cylinder, 1638 DOFs: 15 tangent + 2 residual
    evaluations -> 13 + 4)."""
    if len(norms) < 2 or not norms[-2] > 0.0 or not norms[-1] < norms[-2]:
        return False
    rate = norms[-1] / norms[-2] ** 2
    return rate * norms[-1] ** 2 < 0.1 * tol


def extrapolate(history: list[tuple[float, np.ndarray]], t: float,
                slope0: np.ndarray | None = None) -> np.ndarray:
    """Predictor at load factor t: the Lagrange polynomial through the converged states given
    (up to four: cubic; from two: the linear extrapolation used before). On the 5-step
    cylinder (1638 DOFs) linear took 15 Newton iterations, quadratic 13, cubic 12: the first
    residual of a step fell from ~5e-4 to ~5e-5. With two states, the first at t = 0, and
    ``slope0`` (dx/dt at t = 0, the linear solution per unit load), the quadratic through both
    states with that initial slope."""
    if slope0 is not None and len(history) == 2 and history[0][0] == 0.0:
        t1, x1 = history[1]
        return slope0 * t + (x1 - slope0 * t1) * (t / t1) ** 2
    ts = [h[0] for h in history]
    out = np.zeros_like(history[-1][1])
    for i, (ti, xi) in enumerate(history):
        w = 1.0
        for j, tj in enumerate(ts):
            if j != i:
                w *= (t - tj) / (ti - tj)
        out += w * xi
    return out


def solve_problem(
    problem: Problem,
    *,
    progress: bool = True,
    on_step: Callable[[StepResult], None] | None = None,
) -> Solution:
    """See ``fea.problem.solve``."""
    return NewtonSolver(problem, progress).run(on_step)
