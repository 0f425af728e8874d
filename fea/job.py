"""Job controls of a solve, kept apart from the physics (``fea.problem``), as FElupe keeps
its ``Job``: load stepping, Newton limits and tolerance, the linear solver, the admissible
range of J = det F, and where results go.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

#: Default admissible range of J = det F at every quadrature point of a converged step. The
#: silicones are (nearly) incompressible (J ~ 1); J outside this range is a non-physical
#: branch (e.g. a cavity that collapses under inflation), not a result.
DET_F_RANGE = (0.1, 10.0)


@dataclass
class Job:
    """How a :class:`fea.problem.Problem` is solved and what is written.

    steps: initial number of equal load steps (also the minimum number reported).
    max_newton_iterations: per load step, before the step is cut.
    tolerance: relative convergence tolerance (see docs/fea.md, solver notes).
    linear_solver: ``"auto"`` (PARDISO if available, else SuperLU), ``"pardiso"``, ``"superlu"``.
    det_f_range: (min, max) admissible J at the quadrature points of a converged step.
    output_dir: folder for per-step VTU files and the PVD series (None: nothing written).
    vtu: write VTU files (with ``output_dir``).
    every_step: a VTU per converged step (else only the last one is kept).
    reuse_factorization: ``"never"`` (default), ``"auto"`` (from
        ``fea.linear_solver.REUSE_MIN_UNKNOWNS`` unknowns in PARDISO's symmetric mode) or
        ``"always"`` (any symmetric system): a Newton iteration first solves its tangent by
        GMRES preconditioned with the last factorization, and refactors only when that does
        not converge. Off by default: on the 3D FAE it cost more GMRES work than it saved
        in factorizations (docs/fea.md).
    stabilize: 0 (default: off) or the share of the first step's work that viscous
        pseudo-forces may dissipate (Abaqus' default 2e-4): a step that fails is retried
        stabilized and then polished without them (:mod:`fea.stabilization`).
    """

    steps: int = 10
    max_newton_iterations: int = 25
    tolerance: float = 1e-8
    linear_solver: Literal["auto", "pardiso", "superlu"] = "auto"
    det_f_range: tuple[float, float] = DET_F_RANGE
    output_dir: Path | None = None
    vtu: bool = True
    every_step: bool = True
    reuse_factorization: Literal["auto", "always", "never"] = "never"
    stabilize: float = 0.0

    def __post_init__(self) -> None:
        if not isinstance(self.steps, int) or isinstance(self.steps, bool) or self.steps < 1:
            raise ValueError(f"steps = {self.steps!r} is not allowed: an integer >= 1")
        n = self.max_newton_iterations
        if not isinstance(n, int) or isinstance(n, bool) or n < 1:
            raise ValueError(
                f"max_newton_iterations = {n!r} is not allowed: an integer >= 1")
        if not (isinstance(self.tolerance, int | float) and math.isfinite(self.tolerance)
                and 0.0 < self.tolerance < 1.0):
            raise ValueError(f"tolerance = {self.tolerance!r} is not allowed: in (0, 1)")
        if self.linear_solver not in ("auto", "pardiso", "superlu"):
            raise ValueError(
                f"linear_solver = {self.linear_solver!r} is not allowed: 'auto', 'pardiso' or "
                "'superlu'"
            )
        if self.reuse_factorization not in ("auto", "always", "never"):
            raise ValueError(
                f"reuse_factorization = {self.reuse_factorization!r} is not allowed: 'auto', "
                "'always' or 'never'")
        if not (isinstance(self.stabilize, int | float) and 0.0 <= self.stabilize < 0.1):
            raise ValueError(
                f"stabilize = {self.stabilize!r} is not allowed: in [0, 0.1) (0: off)")
        lo, hi = self.det_f_range
        if not (0.0 < lo < 1.0 < hi and math.isfinite(hi)):
            raise ValueError(
                f"det_f_range = {self.det_f_range!r} is not allowed: 0 < min < 1 < max, finite")
        if self.output_dir is not None:
            self.output_dir = Path(self.output_dir)
