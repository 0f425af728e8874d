"""Sparse pattern (built once) and the direct linear solver of the Newton iterations.

Default: MKL PARDISO through pypardiso (declared for x86_64 in pyproject), in
symmetric-indefinite mode (mtype -2, upper triangle only) when the tangent is symmetric, else
real unsymmetric (mtype 11). The symbolic analysis (ordering, phase 11) is done once per
pattern and kept between Newton iterations and load steps: only the numerical factorization
(phase 22) and the solve (phase 33) run per iteration, since the sparsity pattern never
changes. Fallback where pypardiso does not import: SciPy's SuperLU (``splu``), which is much
slower on 3D systems (DESIGN.md: 3.8 s vs 0.18 s at 12k DOFs).

Symmetry is decided by the caller (``fea.newton``): the hyperelastic tangent is symmetric;
a follower pressure is symmetric after assembly only for a closed cavity (possibly closed by
symmetry planes); it is tested numerically on the first loaded tangent.
"""

from __future__ import annotations

import os

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla


class SparsePattern:
    """CSR structure of the union of COO entries, with the entry -> CSR-position map.

    Build once from the (rows, cols) of all element contributions; afterwards
    ``csr_data(values)`` sums the values (same order as the COO entries) into CSR data with
    one ``bincount`` instead of a sort per iteration.
    """

    def __init__(self, rows: np.ndarray, cols: np.ndarray, n: int) -> None:
        # scipy's C++ COO -> CSR conversion finds the structure; the position of every COO
        # entry is then a search of its (row, col) key among the sorted CSR keys (faster than
        # np.unique(return_inverse) on 10^7 entries).
        rows = rows.astype(np.int64, copy=False)
        cols = cols.astype(np.int64, copy=False)
        ones = np.ones(rows.size, dtype=np.int8)
        structure = sp.csr_matrix((ones, (rows, cols)), shape=(n, n))
        structure.sum_duplicates()
        structure.sort_indices()
        self.n = n
        self.indptr = structure.indptr.astype(np.int64)
        self.col = structure.indices.astype(np.int32)
        self.row = np.repeat(np.arange(n, dtype=np.int64), np.diff(self.indptr))
        self.nnz = self.col.size
        keys = self.row * n + self.col
        self.position = np.searchsorted(keys, rows * n + cols)

    def csr_data(self, values: np.ndarray) -> np.ndarray:
        return np.bincount(self.position, weights=values, minlength=self.nnz)

    def block(self, row_map: np.ndarray, col_map: np.ndarray, upper: bool = False) -> SubPattern:
        """Sub-matrix of rows/cols with ``map >= 0`` (map = new index, -1 = dropped)."""
        r, c = row_map[self.row], col_map[self.col]
        keep = (r >= 0) & (c >= 0)
        if upper:
            keep &= c >= r
        select = np.flatnonzero(keep)
        nrows = int(row_map.max()) + 1 if row_map.size else 0
        ncols = int(col_map.max()) + 1 if col_map.size else 0
        indptr = np.concatenate(([0], np.cumsum(np.bincount(r[select], minlength=nrows))))
        return SubPattern(select, c[select].astype(np.int32), indptr.astype(np.int32),
                          (nrows, ncols))


class SubPattern:
    """A CSR sub-block of a SparsePattern: the data positions it gathers and its structure."""

    def __init__(self, select: np.ndarray, indices: np.ndarray, indptr: np.ndarray,
                 shape: tuple[int, int]) -> None:
        self.select, self.indices, self.indptr, self.shape = select, indices, indptr, shape

    def matrix(self, data: np.ndarray) -> sp.csr_matrix:
        m = sp.csr_matrix((data[self.select], self.indices, self.indptr), shape=self.shape)
        m.has_sorted_indices = True  # rows of the parent are sorted by column
        return m


def pardiso_available() -> bool:
    """True if pypardiso imports and finds MKL.

    pypardiso searches the whole environment for ``mkl_rt`` on every new solver (~0.3 s);
    the path its module-level solver found is reused through PYPARDISO_MKL_RT.
    """
    try:
        import pypardiso
    except (ImportError, OSError):
        return False
    name = getattr(getattr(pypardiso.ps, "libmkl", None), "_name", None)
    if name and "PYPARDISO_MKL_RT" not in os.environ:
        os.environ["PYPARDISO_MKL_RT"] = name
    return True


class LinearSolverError(RuntimeError):
    """The factorization or the solve failed (singular matrix, solver error)."""


class DirectSolver:
    """Factor-and-solve for a fixed pattern; ``kind`` is "pardiso" or "superlu"."""

    def __init__(self, kind: str, symmetric: bool) -> None:
        self.kind = kind
        self.symmetric = symmetric
        self._analysed = False
        self._lu = None
        if kind == "pardiso":
            from pypardiso import PyPardisoSolver

            self._pardiso = PyPardisoSolver(mtype=-2 if symmetric else 11)
            p = self._pardiso
            # Measured on a 29k-DOF P2/P1 sphere (2 cores): nested dissection without
            # scaling/matching and two-level factorization was fastest (0.51 s vs 0.69 s for
            # the defaults) at the same residual (1e-13).
            p.set_iparm(1, 1)  # user-set iparm
            p.set_iparm(2, 2)  # METIS nested dissection ordering
            p.set_iparm(8, 2)  # max iterative refinement steps
            p.set_iparm(10, 8 if symmetric else 13)  # pivot perturbation 1e-8 / 1e-13
            p.set_iparm(11, 0)  # no scaling
            p.set_iparm(13, 0)  # no weighted matching
            p.set_iparm(24, 1)  # two-level parallel factorization
        elif kind != "superlu":
            raise ValueError(f"linear_solver = {kind!r} is not allowed: 'pardiso' or 'superlu'")

    @property
    def description(self) -> str:
        if self.kind == "pardiso":
            mode = "symmetric indefinite" if self.symmetric else "unsymmetric"
            return f"pardiso ({mode})"
        return "superlu"

    def factorize(self, A: sp.csr_matrix) -> None:
        """Numerical factorization of A (the upper triangle if symmetric pardiso)."""
        if self.kind == "superlu":
            try:
                self._lu = spla.splu(A.tocsc())
            except RuntimeError as err:  # "Factor is exactly singular"
                raise LinearSolverError(f"superlu: {err}") from err
            return
        self._A = A
        if not self._analysed:
            self._call(11, np.zeros(A.shape[0]))
            self._analysed = True
        self._call(22, np.zeros(A.shape[0]))

    def solve(self, b: np.ndarray) -> np.ndarray:
        if self.kind == "superlu":
            x = self._lu.solve(b)
        else:
            x = self._call(33, np.asarray(b, dtype=float))
        if not np.all(np.isfinite(x)):
            raise LinearSolverError(f"{self.description}: the solution contains NaN/inf")
        return x

    def _call(self, phase: int, b: np.ndarray) -> np.ndarray:
        from pypardiso.pardiso_wrapper import PyPardisoError

        p = self._pardiso
        p.set_phase(phase)
        try:
            x = p._call_pardiso(self._A, np.asfortranarray(b))
        except PyPardisoError as err:
            raise LinearSolverError(f"pardiso phase {phase}: {err}") from err
        return x

    def release(self) -> None:
        if self.kind == "pardiso" and self._analysed:
            try:
                self._pardiso.set_phase(-1)
                self._pardiso._call_pardiso(self._A, np.zeros((self._A.shape[0], 1)))
            except Exception:
                pass
            self._analysed = False


def choose_solver(requested: str) -> str:
    """'auto' -> pardiso if importable else superlu; explicit 'pardiso' must import."""
    if requested == "auto":
        return "pardiso" if pardiso_available() else "superlu"
    if requested == "pardiso" and not pardiso_available():
        raise ValueError(
            "linear_solver = 'pardiso' is not allowed here: pypardiso does not import on this "
            "platform (use 'auto' or 'superlu')"
        )
    if requested not in ("pardiso", "superlu"):
        raise ValueError(
            f"linear_solver = {requested!r} is not allowed: 'auto', 'pardiso' or 'superlu'"
        )
    return requested


def is_symmetric(A: sp.csr_matrix, rtol: float = 1e-9, seed: int = 0) -> bool:
    """Randomized symmetry test: ||A x - A^T x|| <= rtol ||A x|| for two random x."""
    rng = np.random.default_rng(seed)
    for _ in range(2):
        x = rng.standard_normal(A.shape[0])
        ax = A @ x
        if np.linalg.norm(ax - A.T @ x) > rtol * max(np.linalg.norm(ax), 1e-300):
            return False
    return True

