"""``solve(problem, job)``: Newton-Raphson with adaptive load stepping on a Problem's System,
writing each converged step's fields as it goes when the job names an output folder."""

from __future__ import annotations

from collections.abc import Callable

from fea.job import Job
from fea.newton import NewtonSolver, Progress
from fea.problem import Problem, Solution, StepResult


def solve(
    problem: Problem,
    job: Job | None = None,
    *,
    progress: Progress | None = None,
    on_step: Callable[[StepResult], None] | None = None,
) -> Solution:
    """Solve ``problem`` under the job controls ``job`` (default ``Job()``).

    ``progress(stage, done, total, info)`` is called with ``stage = "solve"`` and the load
    factor reached (``done`` of ``total = 1``), and ``stage = "vtu"`` per file written.
    ``on_step(step)`` is called after each converged step (and after its VTU is written), so a
    run stopped at any time keeps every converged step on disk. Never raises on a failed
    solve: returns ``converged=False`` with ``message`` and the converged steps. A bad problem
    or job raises ``ValueError`` naming the field before any assembly.
    """
    job = job if job is not None else Job()
    solver = NewtonSolver(problem, job, progress)
    callback = on_step
    if job.output_dir is not None and job.vtu:
        from fea.results import StepWriter

        writer = StepWriter(problem, solver.system.basis_u, solver.system.basis_p,
                            job.output_dir, every_step=job.every_step, progress=progress)

        def callback(step: StepResult) -> None:
            writer.write(step)
            if on_step is not None:
                on_step(step)

    return solver.run(callback)
