"""Reused factorization: GMRES on the new tangent, preconditioned by the last PARDISO
factorization, against a fresh factorization per Newton iteration (the same converged
states) and against SciPy's direct solve on a matrix it did not factorize."""

from __future__ import annotations

import copy
import tomllib
from pathlib import Path

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla

import fea
from fea.linear_solver import DirectSolver, pardiso_available, reused_factor_solve
from validation.cli.fea import case_from_dict
from validation.fea_run import run_case

EXAMPLE = Path(fea.__file__).parent / "examples" / "thick_sphere.toml"
needs_pardiso = pytest.mark.skipif(not pardiso_available(), reason="pypardiso not installed")


def _spd(n: int, seed: int) -> sp.csr_matrix:
    """A sparse symmetric indefinite matrix (a shifted 1D Laplacian plus random couplings)."""
    rng = np.random.default_rng(seed)
    lap = sp.diags([-1.0, 2.5, -1.0], [-1, 0, 1], shape=(n, n))
    rows, cols = rng.integers(0, n, 3 * n), rng.integers(0, n, 3 * n)
    extra = sp.coo_matrix((0.1 * rng.standard_normal(3 * n), (rows, cols)), shape=(n, n))
    A = (lap + extra + extra.T).tocsr()
    A.setdiag(A.diagonal() * np.where(np.arange(n) % 7 == 0, -1.0, 1.0))  # indefinite
    return A


@needs_pardiso
def test_gmres_on_an_old_factor_solves_the_new_matrix():
    n = 3000
    A = _spd(n, 1)
    old = A + sp.diags(0.02 * np.random.default_rng(2).standard_normal(n))  # a nearby tangent
    solver = DirectSolver("pardiso", symmetric=True)
    solver.factorize(sp.triu(old, format="csr"))
    b = np.random.default_rng(3).standard_normal(n)
    x, iterations = reused_factor_solve(sp.triu(A, format="csr"), b, solver.solve)
    assert x is not None and 1 <= iterations <= 12
    exact = spla.spsolve(A.tocsc(), b)
    assert np.linalg.norm(x - exact) <= 1e-6 * np.linalg.norm(exact)
    # a factor of an unrelated matrix does not reach the tolerance in 2 iterations: refused
    solver.factorize(sp.triu(_spd(n, 9), format="csr"))
    x, iterations = reused_factor_solve(sp.triu(A, format="csr"), b, solver.solve,
                                        max_iterations=2)
    assert x is None and iterations == 2


@needs_pardiso
def test_reuse_gives_the_fresh_factorization_states_with_fewer_factorizations():
    base = tomllib.loads(EXAMPLE.read_text())
    base["mesh"]["size_mm"] = 2.5
    runs = {}
    for mode in ("never", "always"):
        data = copy.deepcopy(base)
        data.setdefault("solver", {})["reuse_factorization"] = mode
        runs[mode] = run_case(case_from_dict(data), None)
    fresh, reused = runs["never"], runs["always"]
    assert fresh["converged"] and reused["converged"]
    assert fresh["timings"]["reused_factorizations"] == 0
    assert reused["timings"]["reused_factorizations"] > 0
    assert reused["timings"]["factorizations"] < fresh["timings"]["factorizations"]
    assert len(reused["steps"]) == len(fresh["steps"])
    # the same states to the Newton tolerance (1e-8 on the residual): the two runs may stop
    # at different last iterates (up to 5e-8 apart in the radius was seen)
    for a, b in zip(fresh["steps"], reused["steps"], strict=True):
        assert b["inner_radius_mm"] == pytest.approx(a["inner_radius_mm"], rel=1e-6)
    # and both against the closed form, as the example's own test
    assert reused["error_vs_closed_form"]["rel_error_of_stretch_minus_1"] < 1e-2


def test_reuse_mode_is_validated_before_any_work():
    from fea.job import Job

    with pytest.raises(ValueError, match=r"reuse_factorization = 'sometimes' is not allowed"):
        Job(reuse_factorization="sometimes")
