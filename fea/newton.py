"""Newton-Raphson with a backtracking line search and adaptive load stepping.

The load factor t ramps from 0 to 1 in steps of at most ``1 / job.steps``; a failed step is
retried with half the increment (at most ``MAX_CUTS`` times), an easy one lets it grow again.
Convergence is relative (force or energy criterion, volumetric and volume-control residuals,
prescribed displacements reached); a converged step whose state is not physical (J outside
``job.det_f_range``, or cavities that shrink under their inflating pressure) counts as
failed. The criteria, their reasons and measurements: docs/fea.md, "Solver notes".
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from fea.constraints import reactions
from fea.job import Job
from fea.linear_solver import (
    REUSE_MIN_UNKNOWNS,
    DirectSolver,
    LinearSolverError,
    choose_solver,
    is_symmetric,
    reused_factor_solve,
)
from fea.problem import Problem, Rotation, Solution, StepResult
from fea.rigid import make_system
from fea.stabilization import (
    POLISH_ITERATIONS,
    Stabilization,
    add_diagonal,
    diagonal_positions,
    lumped_mass,
)
from fea.system import Evaluation

#: ``progress(stage, done, total, info)``: the project's plain progress callback.
Progress = Callable[..., None]

MAX_CUTS = 8
EASY_ITERATIONS = 4
GROWTH = 1.5
LINE_SEARCH_CUTS = 6
#: A step has stalled when its last STALL_WINDOW residuals stay above STALL_RATIO of the
#: smallest one before them (from iteration STALL_FROM): a plateau at a fold's bifurcation
#: that the remaining iterations would not leave (docs/fea.md, "Stabilization").
STALL_WINDOW = 5
STALL_RATIO = 0.9
STALL_FROM = 8
#: A stabilized step that fails is retried with the damping raised this much, at most
#: DAMPING_RAISES times (Abaqus' adaptive stabilization raises it likewise).
DAMPING_GROWTH = 10.0
DAMPING_RAISES = 2
DIVERGENCE = 1e10
#: A Newton iteration tries a reused factorization (``Job.reuse_factorization``) only when
#: the step's last residual fell below this fraction of the one before.
REUSE_RATIO = 0.1
FORCE_FLOOR = 1e-6


@dataclass
class Timings:
    assembly_s: float = 0.0
    residual_s: float = 0.0
    linear_solve_s: float = 0.0
    setup_s: float = 0.0
    linear_analysis_s: float = 0.0
    factorizations: int = 0
    reused_factorizations: int = 0  # Newton iterations solved by GMRES on an old factor
    failed_reuses: int = 0  # tries that did not converge (then factorized)
    krylov_iterations: int = 0

    def as_dict(self) -> dict[str, float]:
        """Wall times of the whole solve (s) and counts. assembly_s: residual + tangent
        evaluations; residual_s: residual-only evaluations (line search); linear_solve_s:
        numerical factorizations and solves, and the GMRES solves on a reused factorization;
        linear_analysis_s: the one-off symbolic analysis (not in linear_solve_s); setup_s:
        bases, pattern, constraints; reused_factorizations: Newton iterations solved without
        a new factorization; krylov_iterations: their GMRES iterations (also failed tries)."""
        return {
            "setup_s": self.setup_s,
            "assembly_s": self.assembly_s,
            "residual_s": self.residual_s,
            "linear_solve_s": self.linear_solve_s,
            "linear_analysis_s": self.linear_analysis_s,
            "factorizations": float(self.factorizations),
            "reused_factorizations": float(self.reused_factorizations),
            "failed_reuses": float(self.failed_reuses),
            "krylov_iterations": float(self.krylov_iterations),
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
    stabilization: dict | None = None  # a stabilized step's viscous energy and force


class NewtonSolver:
    """Drives the load stepping of one Problem on its System."""

    def __init__(self, problem: Problem, job: Job | None = None,
                 progress: Progress | None = None) -> None:
        t0 = time.perf_counter()
        self.problem = problem
        self.job = job = job if job is not None else Job()
        kind = choose_solver(job.linear_solver)
        self.system = make_system(problem)
        self.system.keep_surface_data = True  # for the symmetry test of the first tangent
        self.kind = kind
        self.solver: DirectSolver | None = None
        self.progress = progress
        self._t_done = 0.0  # the last converged load factor (for progress reports)
        self.timings = Timings()
        self.timings.setup_s = time.perf_counter() - t0
        s = self.system
        self.ff = None
        self.fc = s.pattern.block(s.free_map, s.con_map)
        self.con = s.dirichlet.dofs
        self._symmetric: bool | None = None  # the first tangent's test, kept across holds
        # held bodies add constant values only, so a hold never needs the full tangent
        self._moving = self._prescribed_motion()
        w = s.cell.weight.sum(axis=1)
        volume = float(w.sum())
        # the softest material's modulus: a volume mean is dominated by a steel coil (2 % of
        # the volume raised the floor 1e4-fold above the cavity load, loosening the test)
        mu = float(2.0 * s.mf.c10.min())
        # force ~ stress * area; plane strain: per unit thickness, area ~ L
        area = np.sqrt(volume) if s.analysis == "plane_strain" else volume ** (2.0 / 3.0)
        self.force_floor = FORCE_FLOOR * mu * area
        self.stab: Stabilization | None = None
        self._diag: tuple[np.ndarray, np.ndarray] | None = None
        if job.stabilize > 0.0:
            mass = np.zeros(s.n)
            m = lumped_mass(s.basis_u)
            mass[: m.size] = m
            free = np.zeros(s.n, dtype=bool)
            free[s.free_dofs] = True
            self.stab = Stabilization(mass * free, job.stabilize)

    # -- linear algebra --------------------------------------------------------------------
    def _solver_for(self, ev: Evaluation) -> DirectSolver:
        """Create the solver on the first tangent: symmetric mode if the tangent is.

        The cell terms are symmetric by construction; the surface terms (load stiffness,
        volume-control border) are tested alone, relative to their own size, so that a stiff
        coil cannot hide an unsymmetric pressure term.
        """
        if self.solver is None:
            s = self.system
            symmetric = True if self._symmetric is None else self._symmetric
            if ev.surface_data is not None:
                surface = s.pattern.block(s.free_map, s.free_map).matrix(ev.surface_data)
                symmetric = is_symmetric(surface)
            self._symmetric = symmetric
            s.keep_surface_data = False
            upper = symmetric and self.kind == "pardiso"
            self.ff = s.pattern.block(s.free_map, s.free_map, upper=upper)
            if upper and not self._moving:
                # assemble straight into the solver's upper triangle from now on (the full
                # tangent is only needed for K_fc dc, i.e. nonzero prescribed displacements)
                s.reduce_output(self.ff.target(), self.ff.select.size)
                self.ff.direct = True
                ev.data = self.ff.target_data(ev.data)
            self.solver = DirectSolver(self.kind, symmetric)
        return self.solver

    def _breaks(self) -> list[float]:
        """Load factors in (0, 1) that steps land on: the knots of the load paths (the ends
        of a case's stages, ``fea.case_stages``) and the holds' ends."""
        p = self.problem
        paths = [ld.path for ld in p.loads] + [b.path for b in p.rigid_bodies]
        ts = {t for path in paths if path is not None for t, _ in path}
        ts.update(t for b in p.rigid_bodies for hold in b.holds for t in hold)
        return sorted(t for t in ts if 0.0 < t < 1.0)

    def _apply_holds(self, t: float, x: np.ndarray) -> bool:
        """Hold or release rigid bodies at load factor t (``RigidSystem.hold``); a changed
        prescribed set needs a new linear solver (its pattern) and new constraint blocks."""
        s = self.system
        if not hasattr(s, "hold") or not s.hold(t, x):
            return False
        if self.solver is not None:
            self.solver.release()
        self.solver, self.ff = None, None
        self.fc = s.pattern.block(s.free_map, s.con_map)
        self.con = s.dirichlet.dofs
        held = ", ".join(sorted(s.held)) or "none"
        self._report(t, f"rigid bodies held from t = {t:.4g}: {held}")
        return True

    def _prescribed_motion(self) -> bool:
        """Any nonzero prescribed displacement or a rotation (needs the full tangent)."""
        d = self.system.dirichlet
        return any(isinstance(c, Rotation) for c in self.problem.constraints) or bool(
            np.any(d.values(1.0)))

    def _reuse(self, solver: DirectSolver, n: int) -> bool:
        mode = self.job.reuse_factorization
        upper = solver.symmetric and solver.kind == "pardiso"
        return upper and solver.factorized and (
            mode == "always" or (mode == "auto" and n >= REUSE_MIN_UNKNOWNS))

    def _linear_solve(self, ev: Evaluation, rhs: np.ndarray, try_reuse: bool = False
                      ) -> tuple[np.ndarray, bool]:
        """(dx, reused): ``try_reuse`` first tries the last factorization (``_reuse``)."""
        t0 = time.perf_counter()
        solver = self._solver_for(ev)
        A = self.ff.matrix(ev.data)
        if self.stab is not None and self.stab.active:
            if self._diag is None:
                self._diag = diagonal_positions(A)
            A = add_diagonal(A, self.stab.diagonal()[self.system.free_dofs], *self._diag)
        if try_reuse and self._reuse(solver, rhs.size):
            dx, iterations = reused_factor_solve(A, rhs, solver.solve)
            self.timings.krylov_iterations += iterations
            if dx is not None:
                self.timings.reused_factorizations += 1
                self.timings.linear_solve_s += time.perf_counter() - t0
                return dx, True
            self.timings.failed_reuses += 1
        before = solver.analysis_s
        solver.factorize(A)
        dx = solver.solve(rhs)
        analysis = solver.analysis_s - before
        self.timings.linear_analysis_s += analysis
        self.timings.linear_solve_s += time.perf_counter() - t0 - analysis
        self.timings.factorizations += 1
        return dx, False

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
        if s.n_w:  # embedded wires: stretch residual (fea.embedded), weighted by A dS
            parts.append(np.linalg.norm(r[s.w0 : s.w0 + s.n_w]) / s.embedded.weight_norm)
        if s.vc is not None:
            parts.append(abs(r[-1]) / s.ramp.target(t))
        return float(sum(v * v for v in parts)), [float(v) for v in parts]

    def _evaluate(self, x: np.ndarray, t: float, tangent: bool) -> Evaluation:
        t0 = time.perf_counter()
        ev = self.system.evaluate(x, t, tangent)
        if self.stab is not None and self.stab.active:
            ev.residual = ev.residual + self.stab.force(x)
        dt = time.perf_counter() - t0
        if tangent:
            self.timings.assembly_s += dt
        else:
            self.timings.residual_s += dt
        return ev

    # -- one load step ---------------------------------------------------------------------
    def step(self, x_start: np.ndarray, t: float, base: np.ndarray | None = None,
             max_iterations: int | None = None) -> StepOutcome:
        """Newton iterations at load factor t from the predictor x_start (``base``: the last
        converged state, for the energy scale of the step; default x_start; at most
        ``max_iterations``, default the job's)."""
        j = self.job
        n_max = j.max_newton_iterations if max_iterations is None else max_iterations
        s = self.system
        x = x_start.copy()
        u_base = (x_start if base is None else base)[: s.n_u]
        target_c = s.dirichlet.values(t)
        if not self._moving:  # constant values (a hold's): drop the predictor's round-off
            x[self.con] = target_c
        ev = self._evaluate(x, t, True)
        if not ev.min_det_f > 0:
            return StepOutcome(False, x, None, 0, [], self._inverted(ev))
        norms: list[float] = []
        merit, parts = self._norms(ev, x, t)
        merit0 = merit
        reference = None  # merit after the first iteration, for divergence detection
        energy_ref = 0.0  # largest |dx_u . R_u| of this step's iterations (energy criterion)
        first_dx = None
        reuse_failed = False  # a failed try ends the tries for this step
        for it in range(1, n_max + 1):
            dc = target_c - x[self.con]
            rhs = -ev.residual[s.free_dofs]
            if self.con.size and np.any(dc):
                rhs -= self.fc.matrix(ev.data) @ dc
            # an old factorization only preconditions well once the step converges fast
            history = [np.sqrt(merit0), *norms]
            try_reuse = (not reuse_failed and len(history) >= 2
                         and history[-1] < REUSE_RATIO * history[-2])
            try:
                dxf, reused = self._linear_solve(ev, rhs, try_reuse)
                reuse_failed = reuse_failed or (try_reuse and not reused)
            except LinearSolverError as err:
                return StepOutcome(False, x, ev, it, norms, f"linear solver failure: {err}")
            dx = np.zeros(s.n)
            dx[s.free_dofs] = dxf
            dx[self.con] = dc
            first_dx = dx if it == 1 else first_dx
            # skip the tangent of a trial that the quadratic rate predicts to be converged
            likely_done = 10.0 * merit < j.tolerance or predicted_converged(
                history, j.tolerance)
            slope = float(dxf @ ev.residual[s.free_dofs])
            trial, trial_ev, reason = self._line_search(x, dx, t, merit, not likely_done, slope)
            if trial is None:
                return StepOutcome(False, x, ev, it, norms, reason)
            energy = self._correction_energy(trial - x, trial_ev, ev)
            x, ev = trial, trial_ev
            energy_ref = max(energy_ref, energy, self._step_work(x[: s.n_u] - u_base, ev))
            energy_done = 0.0 < energy <= j.tolerance**2 * energy_ref
            merit, parts = self._norms(ev, x, t)
            norms.append(float(np.sqrt(merit)))
            self._report(self._t_done, f"t = {t:.4g}: iteration {it}, residual {norms[-1]:.2e}")
            done = (parts[0] <= j.tolerance or energy_done) and all(
                v <= j.tolerance for v in parts[1:])
            done = done and not np.any(target_c - x[self.con])
            if done:
                return StepOutcome(True, x, ev, it, norms, first_dx=first_dx)
            reference = merit if reference is None else reference
            if not np.isfinite(merit) or merit > DIVERGENCE * max(reference, 1e-300):
                return StepOutcome(False, x, ev, it, norms, "diverged (residual grew)")
            if stalled(norms):
                return StepOutcome(False, x, ev, it, norms, (
                    f"stalled: the residual stayed at {norms[-1]:.2e} for {STALL_WINDOW} "
                    f"iterations (relative residuals {', '.join(f'{v:.2e}' for v in parts)})"))
            if ev.data is None:
                ev = self._evaluate(x, t, True)
        return StepOutcome(
            False, x, ev, n_max, norms,
            f"no convergence in {n_max} Newton iterations "
            f"(relative residuals {', '.join(f'{v:.2e}' for v in parts)})",
        )

    def _stabilized_step(self, x: np.ndarray, t: float, t_new: float) -> StepOutcome:
        """The step t -> t_new from x with viscous forces (:mod:`fea.stabilization`), the
        damping raised by ``DAMPING_GROWTH`` after a failure (at most ``DAMPING_RAISES``
        times; a raise that worked is kept for the next steps), then polished without them;
        the outcome's ``stabilization`` says how it ended."""
        s = self.system
        stab = self.stab
        c_start = stab.c
        spent = 0  # Newton iterations of failed tries
        for raises in range(DAMPING_RAISES + 1):
            stab.start(x, t_new - t)
            try:
                out = self.step(x, t_new)
                if out.converged:
                    dissipated = stab.dissipated(out.x)
                    scale = max(out.evaluation.external_norm, self.force_floor)
                    force_ratio = float(
                        np.linalg.norm(stab.force(out.x)[s.free_dofs]) / scale)
            finally:
                stab.stop()
            if out.converged:
                break
            spent += out.iterations
            if raises < DAMPING_RAISES:
                stab.c *= DAMPING_GROWTH
                self._report(t, f"stabilized step to t = {t_new:.4g} failed ({out.reason}); "
                                f"damping x{stab.c / stab.c0:g}")
        if not out.converged:
            stab.c = c_start
            out.iterations = spent
            out.reason = (f"stabilized step (damping up to x{DAMPING_GROWTH**DAMPING_RAISES:g}"
                          f"): {out.reason}")
            return out
        work = self._step_work(out.x[: s.n_u] - x[: s.n_u], out.evaluation)
        polish = self.step(out.x, t_new, x, max_iterations=POLISH_ITERATIONS)
        info = {
            "damping_factor": stab.c / stab.c0,
            "dissipated_energy_ratio": dissipated / work if work > 0.0 else float("nan"),
            "viscous_force_ratio": force_ratio,
            "stabilized_iterations": out.iterations,
            "polished": polish.converged,
        }
        kept = polish if polish.converged else out
        kept.iterations = spent + out.iterations + polish.iterations
        kept.stabilization = info
        return kept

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

        A trial (the full step or a halved one) is also accepted when the merit grew but the
        directional derivative along the step, dx . R, shrank to half (``slope`` at the
        start): a stiff part's linearised rotation raises the residual norm a lot while the
        step is good, and an inflating membrane's energy along dx is stationary long before
        its residual norm falls (docs/fea.md, Solver notes: 38 -> 26 iterations on fau_3d).
        """
        free = self.system.free_dofs
        base = x
        if self.con.size and np.any(dx[self.con]):
            # a prescribed increment is applied whole, only the free part is backtracked: a
            # scaled one would leave the constraint unmet and start the next iteration over
            jump = np.zeros_like(dx)
            jump[self.con] = dx[self.con]
            base, dx = x + jump, dx - jump
            ev0 = self._evaluate(base, t, tangent=False)
            ok = ev0.min_det_f > 0 and np.isfinite(ev0.residual).all()
            merit = self._norms(ev0, base, t)[0] if ok else np.inf
            slope = float(dx[free] @ ev0.residual[free]) if ok else slope
        alpha = 1.0
        best: tuple[float, np.ndarray, Evaluation] | None = None
        inverted = None
        for k in range(LINE_SEARCH_CUTS + 1):
            trial = base + alpha * dx
            ev = self._evaluate(trial, t, tangent=tangent and k == 0)
            if ev.min_det_f > 0 and np.isfinite(ev.residual).all():
                m, _ = self._norms(ev, trial, t)
                if m < merit or merit == 0.0 or abs(
                        dx[free] @ ev.residual[free]) <= 0.5 * abs(slope):
                    return trial, ev, ""
                if best is None or m < best[0]:
                    best = (m, trial, ev)
            elif ev.min_det_f <= 0:
                inverted = ev
            alpha *= 0.5
        if best is not None and inverted is None:  # no trial lowered the merit or the slope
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

    # -- physical admissibility -----------------------------------------------------------
    def _unphysical(self, out: StepOutcome, volumes_before: dict[str, float],
                    t_before: float, t_new: float) -> str:
        """Why a converged state is not physical ("" if it is).

        J = det F must lie in ``job.det_f_range`` at every quadrature point; and, under
        pressure loads alone (no prescribed motion), the second-order work of the step on
        the cavities ``sum_b (p_b - p_b,before) (V_b - V_b,before)`` must not be negative:
        on a stable path a cavity does not shrink while its own pressure rises, nor grow
        while it falls. The increments, not the pressures, weigh the volume changes: in a
        staged load a held cavity is squeezed by its neighbours, and a deflated one shrinks
        (for a proportional load the two are the same test). A cavity is a loaded boundary
        that encloses a positive volume when undeformed (an outer face pulled by a negative
        pressure is not one).
        """
        ev = out.evaluation
        lo, hi = self.job.det_f_range
        if ev is not None and not lo <= ev.min_det_f <= ev.max_det_f <= hi:
            return (f"unphysical state: J = det F in [{ev.min_det_f:.3g}, {ev.max_det_f:.3g}], "
                    f"outside the admissible range [{lo:g}, {hi:g}]")
        loads = [ld for ld in self.problem.loads if self._volumes0[ld.boundary] > 0.0]
        if ev is None or not loads or self._prescribed_motion():
            return ""
        p_new = self.system.pressures(t_new, out.x)
        p_before = self.system.pressures(t_before, out.x)
        dp = {ld.boundary: p_new[ld.boundary] - p_before[ld.boundary] for ld in loads}
        work = sum(dp[ld.boundary] * (ev.volumes[ld.boundary] - volumes_before[ld.boundary])
                   for ld in loads)
        size = sum(abs(dp[ld.boundary]) * volumes_before[ld.boundary] for ld in loads)
        if work < -1e-9 * size:
            change = ", ".join(
                f"{ld.boundary!r} {volumes_before[ld.boundary]:.6g} -> "
                f"{ev.volumes[ld.boundary]:.6g} mm^3" for ld in loads)
            return f"unphysical state: the cavities shrank under inflation ({change})"
        return ""

    # -- load stepping ---------------------------------------------------------------------
    def _report(self, t: float, info: str) -> None:
        if self.progress is not None:
            self.progress("solve", t, 1.0, info)

    def run(self, on_step: Callable[[StepResult], None] | None) -> Solution:
        p = self.problem
        s = self.system
        t_wall = time.perf_counter()
        x = np.zeros(s.n)
        t = 0.0
        history = [(0.0, x)]  # the last four converged (load factor, state), for the predictor
        slope0 = None  # dx/dt at t = 0: the first step's first (linear) correction / its t
        dt_max = 1.0 / self.job.steps
        dt = dt_max
        dt_min = dt_max / 2**MAX_CUTS
        steps: list[StepResult] = []
        message = "converged"
        total_iterations = 0
        volumes = dict(self._evaluate(x, 0.0, False).volumes)
        self._volumes0 = dict(volumes)
        unphysical = ""  # the first non-physical state met since the last converged step
        stabilizing = False  # once a step needed stabilization, the next ones start with it
        stabilized = polished = 0
        self._report(0.0, f"{s.n} DOFs")
        breaks = self._breaks()
        self._apply_holds(0.0, x)
        try:
            while t < 1.0 - 1e-12:
                t_new = min(1.0, t + dt)
                if 1.0 - t_new < 1e-9:
                    t_new = 1.0
                # every stage ends (and a hold begins) exactly at a converged state
                t_new = min([t_new, *(b for b in breaks if b > t + 1e-12)])
                if stabilizing:
                    out = self._stabilized_step(x, t, t_new)
                else:
                    x_pred = extrapolate(history, t_new, slope0)
                    out = self.step(x_pred, t_new, x)
                    if not out.converged and len(history) > 1:
                        # the extrapolated predictor can be worse than the last state: retry
                        total_iterations += out.iterations
                        out = self.step(x, t_new)
                    if not out.converged and self.stab is not None and self.stab.ready:
                        total_iterations += out.iterations
                        self._report(t, f"step to t = {t_new:.4g} failed ({out.reason}); "
                                        "stabilized retry")
                        out = self._stabilized_step(x, t, t_new)
                        stabilizing = out.converged
                total_iterations += out.iterations
                if out.converged:
                    reason = self._unphysical(out, volumes, t, t_new)
                    if reason:
                        out.converged, out.reason = False, reason
                        unphysical = unphysical or reason
                if out.converged:
                    if len(history) == 1 and out.first_dx is not None:
                        slope0 = out.first_dx / t_new
                    if self.stab is not None and not self.stab.ready:
                        self.stab.calibrate(out.x - x, self._step_work(
                            out.x[: s.n_u] - x[: s.n_u], out.evaluation), t_new - t)
                    if out.stabilization is not None:
                        stabilized += 1
                        polished += bool(out.stabilization["polished"])
                    history = [*history[-3:], (t_new, out.x)]
                    x, t = out.x, t_new
                    if self._apply_holds(t, x):
                        # the predictor's polynomial spans a change of constraints: restart it
                        history, slope0 = [(t, x)], None
                    self._t_done = t
                    volumes = dict(out.evaluation.volumes)
                    unphysical = ""
                    result = self._step_result(out, t)
                    steps.append(result)
                    self._report(t, self._status(len(steps), out.iterations, total_iterations))
                    if on_step is not None:
                        on_step(result)
                    if out.iterations <= EASY_ITERATIONS:
                        dt = min(dt_max, dt * GROWTH)
                else:
                    dt *= 0.5
                    self._report(t, f"step to t = {t_new:.4g} failed ({out.reason}); cut")
                    if dt < dt_min * (1 - 1e-12):
                        message = (
                            f"max step cuts ({MAX_CUTS}) reached at load factor {t:.6g} "
                            f"(trying {t_new:.6g}): {out.reason}"
                        )
                        if unphysical and unphysical != out.reason:
                            message += f"; larger steps converged to an {unphysical}"
                        break
        finally:
            if self.solver is not None:
                self.solver.release()
        converged = bool(steps) and t >= 1.0 - 1e-12 and message == "converged"
        if not steps and message == "converged":
            message = "no step converged"
        if stabilized:
            message += (f" ({stabilized} steps stabilized, {polished} of them polished to "
                        "equilibrium)")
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
            job=self.job,
        )

    def _status(self, step: int, iterations: int, total_iterations: int) -> str:
        """One line for the progress callback: step, iterations, seconds per iteration."""
        n = max(total_iterations, 1)
        tm = self.timings
        return (f"step {step} ({iterations} it), {self.system.n} DOFs, asm "
                f"{(tm.assembly_s + tm.residual_s) / n:.2f} lin {tm.linear_solve_s / n:.2f} s/it")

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
            extra={
                **({"rigid_bodies": dict(ev.rigid_bodies)} if ev.rigid_bodies else {}),
                **({"stabilization": out.stabilization} if out.stabilization else {}),
                **({"contact": dict(ev.contact)} if ev.contact is not None else {}),
            },
        )


def stalled(norms: list[float]) -> bool:
    """Whether the last ``STALL_WINDOW`` residual norms all stay above ``STALL_RATIO`` of the
    smallest one before them (checked from iteration ``STALL_FROM``)."""
    if len(norms) < max(STALL_FROM, STALL_WINDOW + 1):
        return False
    return min(norms[-STALL_WINDOW:]) > STALL_RATIO * min(norms[:-STALL_WINDOW])


def predicted_converged(norms: list[float], tol: float) -> bool:
    """Whether the next residual norm, from the quadratic rate r_k+1 = C r_k^2 with C fitted
    to the last two norms, is below tol / 10. A right guess saves the tangent at the converged
    state; a wrong one costs one tangent evaluation (docs/fea.md, solver notes)."""
    if len(norms) < 2 or not norms[-2] > 0.0 or not norms[-1] < norms[-2]:
        return False
    rate = norms[-1] / norms[-2] ** 2
    return rate * norms[-1] ** 2 < 0.1 * tol


def extrapolate(history: list[tuple[float, np.ndarray]], t: float,
                slope0: np.ndarray | None = None) -> np.ndarray:
    """Predictor at load factor t: the Lagrange polynomial through the converged states given
    (up to four: cubic; docs/fea.md compares the orders). With two states, the first at t = 0, and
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
