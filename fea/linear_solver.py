"""Sparse pattern (built once) and the direct linear solver of the Newton iterations.

Default: MKL PARDISO through pypardiso (declared for x86_64 in pyproject), in
symmetric-indefinite mode (mtype -2, upper triangle only) when the tangent is symmetric, else
real unsymmetric (mtype 11). The symbolic analysis (ordering, phase 11) is done once per
pattern and kept between Newton iterations and load steps: only the numerical factorization
(phase 22) and the solve (phase 33) run per iteration, since the sparsity pattern never
changes. Fallback where pypardiso does not import: SciPy's SuperLU (``splu``), which is much
slower on 3D systems (DESIGN.md: 3.8 s vs 0.18 s at 12k DOFs).

pardiso is called through ctypes here (pypardiso's library handle and state), with the
1-based int32 structure converted once per pattern instead of per call, and on one MKL
thread below ``SINGLE_THREAD_BELOW`` unknowns (small systems gain nothing from a second
thread, and lose up to 15x when the other core is busy: MKL's threads spin-wait for it). In
symmetric mode the system assembles straight into the free-free upper triangle
(``SubPattern.target``, ``System.reduce_output``), so the matrix is not gathered per iteration.

Symmetry is decided by the caller (``fea.newton``): the hyperelastic tangent is symmetric;
a follower pressure is symmetric after assembly only for a closed cavity (possibly closed by
symmetry planes); it is tested numerically on the first loaded tangent.
"""

from __future__ import annotations

import contextlib
import ctypes
import glob
import os
import sys
import time

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla


class SparsePattern:
    """CSR structure of the union of element blocks, with the entry -> CSR-position map.

    Unknowns are grouped in "nodes" with contiguous dofs (a P2 node has ``dim`` displacement
    dofs, a pressure dof or the volume-control pressure one). Each block of element matrices
    couples row nodes ``(e, ra)`` of block size ``bs_r`` with column nodes ``(e, cb)`` of block
    size ``bs_c``; its values are laid out ``(e, ra, bs_r, cb, bs_c)``. The structure is found
    on node pairs (``np.unique`` on ~10x fewer keys than dof pairs), and the CSR position of
    every value is arithmetic. ``csr_data(values)`` then sums the values (a list, one array per
    block, in order) into CSR data with one ``bincount`` per iteration.
    """

    def __init__(
        self,
        blocks: list[tuple[np.ndarray, int, np.ndarray, int]],
        node_start: np.ndarray,
        node_size: np.ndarray,
    ) -> None:
        nn = node_size.size
        n = int(node_start[-1] + node_size[-1])
        keys = []
        for rn, _, cn, _ in blocks:
            keys.append((rn[:, :, None].astype(np.int64) * nn + cn[:, None, :]).ravel())
        unique, inverse = np.unique(np.concatenate(keys), return_inverse=True)
        pr, pc = unique // nn, unique % nn
        width = node_size[pc]  # dof columns each node pair contributes to a row
        ends = np.cumsum(width)
        row_len = np.bincount(pr, weights=width, minlength=nn).astype(np.int64)
        first_end = np.concatenate(([0], np.cumsum(row_len)))[pr]  # cum width before row pr
        offset = ends - width - first_end  # column offset of the pair inside its node row
        node_row0 = np.concatenate(([0], np.cumsum(node_size * row_len)))[:-1]
        base = node_row0[pr] + offset
        self.n = n
        self.nnz = int(np.sum(node_size * row_len))
        # CSR structure
        indptr = np.zeros(n + 1, dtype=np.int64)
        for c in range(int(node_size.max())):
            has = node_size > c
            indptr[node_start[has] + c + 1] = row_len[has]
        self.indptr = np.cumsum(indptr)
        col = np.empty(self.nnz, dtype=np.int32)
        for bs_r in np.unique(node_size[pr]):
            for bs_c in np.unique(width):
                sel = np.flatnonzero((node_size[pr] == bs_r) & (width == bs_c))
                L = row_len[pr[sel]]
                for c in range(bs_r):
                    for d in range(bs_c):
                        col[base[sel] + c * L + d] = node_start[pc[sel]] + d
        self.col = col
        self.row = np.repeat(np.arange(n, dtype=np.int64), np.diff(self.indptr))
        # value positions, block by block, in the (e, ra, bs_r, cb, bs_c) layout
        self.block_start = []  # offset of each block's first value in ``position``
        self.block_stride = []  # values per element of each block
        positions = []
        at = 0
        for (rn, bs_r, cn, bs_c), k in zip(blocks, keys, strict=True):
            inv = inverse[at : at + k.size].reshape(rn.shape[0], rn.shape[1], cn.shape[1])
            at += k.size
            L = row_len[rn][:, :, None, None, None]
            pos = (base[inv][:, :, None, :, None]
                   + np.arange(bs_r)[None, None, :, None, None] * L
                   + np.arange(bs_c)[None, None, None, None, :])
            positions.append(pos.ravel())
            self.block_start.append(sum(q.size for q in positions[:-1]))
            self.block_stride.append(int(np.prod(pos.shape[1:])))  # also for 0 elements
        self.position = np.concatenate(positions)

    def positions(self, blocks: list[int], e0: int = 0, e1: int | None = None) -> np.ndarray:
        """Value positions of elements e0..e1 of the given blocks, concatenated in order."""
        out = []
        for b in blocks:
            start, stride = self.block_start[b], self.block_stride[b]
            end = (self.block_start[b + 1] if b + 1 < len(self.block_start)
                   else self.position.size)
            stop = end if e1 is None else start + e1 * stride
            out.append(self.position[start + e0 * stride : stop])
        return np.concatenate(out) if out else np.zeros(0, dtype=np.int64)

    def partial_data(self, positions: np.ndarray, values: list[np.ndarray],
                     size: int | None = None, out: np.ndarray | None = None) -> np.ndarray:
        """CSR data of some blocks' values (``positions`` from ``positions``, or remapped into
        another layout of ``size`` entries); ``out``: scratch for the concatenated values."""
        flat = np.concatenate([v.reshape(-1) for v in values], out=out)
        return np.bincount(positions, weights=flat, minlength=self.nnz if size is None else size)

    def csr_data(self, values: list[np.ndarray]) -> np.ndarray:
        """CSR data from the per-block values (in the blocks' order and layout)."""
        return np.bincount(self.position, weights=np.concatenate(
            [v.ravel() for v in values]), minlength=self.nnz)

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
                          (nrows, ncols), self.nnz)


class SubPattern:
    """A CSR sub-block of a SparsePattern: the data positions it gathers and its structure."""

    def __init__(self, select: np.ndarray, indices: np.ndarray, indptr: np.ndarray,
                 shape: tuple[int, int], parent_nnz: int) -> None:
        self.select, self.indices, self.indptr, self.shape = select, indices, indptr, shape
        self.parent_nnz = parent_nnz
        self.direct = False  # data is already in this layout (see ``target``)

    def target(self) -> np.ndarray:
        """Parent entry -> position in this block's data, ``nnz`` for dropped entries."""
        out = np.full(self.parent_nnz, self.select.size, dtype=np.int64)
        out[self.select] = np.arange(self.select.size)
        return out

    def target_data(self, data: np.ndarray) -> np.ndarray:
        """The parent's data converted to this layout (with the dump slot)."""
        return np.append(data[self.select], 0.0)

    def matrix(self, data: np.ndarray) -> sp.csr_matrix:
        """CSR matrix from the parent's data, or from this layout's own (``direct``; the
        last entry is the dump slot of dropped entries)."""
        values = data[: self.select.size] if self.direct else data[self.select]
        m = sp.csr_matrix((values, self.indices, self.indptr), shape=self.shape)
        m.has_sorted_indices = True  # rows of the parent are sorted by column
        return m


def pardiso_available() -> bool:
    """True if pypardiso imports and finds MKL.

    pypardiso searches the whole environment tree for ``mkl_rt`` on every new solver (0.2 to
    0.5 s, also at import); pointing PYPARDISO_MKL_RT at ``<prefix>/lib/libmkl_rt.so*`` (where
    the MKL wheel puts it) when it is there skips that search.
    """
    if "PYPARDISO_MKL_RT" not in os.environ:
        found = sorted(glob.glob(os.path.join(sys.prefix, "lib", "libmkl_rt.so*")), key=len)
        if found:
            os.environ["PYPARDISO_MKL_RT"] = found[0]
    try:
        import pypardiso
    except (ImportError, OSError):
        return False
    name = getattr(getattr(pypardiso.ps, "libmkl", None), "_name", None)
    if name and "PYPARDISO_MKL_RT" not in os.environ:
        os.environ["PYPARDISO_MKL_RT"] = name
    return True


#: Below this many unknowns pardiso runs on one MKL thread: on 2.8k-DOF cylinders two threads
#: made the 15 factorizations+solves 0.04 s idle but 0.61 s while another process kept one
#: core busy (MKL's threads spin-wait for the busy core); 1 thread: 0.04 s in both cases.
SINGLE_THREAD_BELOW = 20000


#: Reused factorization (``Job.reuse_factorization = "auto"``, not the default): from this
#: many unknowns, and
#: only in PARDISO's symmetric mode, a Newton iteration first tries GMRES on its new tangent
#: preconditioned by the last factorization; it refactors when GMRES does not reach
#: ``REUSE_RTOL`` in ``REUSE_MAX_ITERATIONS`` (one unrestarted cycle).
REUSE_MIN_UNKNOWNS = 50_000
REUSE_RTOL = 1e-8
REUSE_MAX_ITERATIONS = 12


def reused_factor_solve(upper: sp.csr_matrix, b: np.ndarray, factor_solve,
                        rtol: float = REUSE_RTOL, max_iterations: int = REUSE_MAX_ITERATIONS
                        ) -> tuple[np.ndarray | None, int]:
    """Solve A x = b, A symmetric given by its upper triangle, by GMRES preconditioned with
    an earlier factorization's ``factor_solve``; ``(x, iterations)``, x None when the true
    relative residual ||b - A x|| / ||b|| is still above ``rtol``."""
    diag = upper.diagonal()
    lower = upper.T.tocsr()

    def matvec(x: np.ndarray) -> np.ndarray:
        return upper @ x + lower @ x - diag * x

    n = b.size
    A = spla.LinearOperator((n, n), matvec=matvec, dtype=float)
    M = spla.LinearOperator((n, n), matvec=factor_solve, dtype=float)
    count = [0]

    def tick(_: float) -> None:
        count[0] += 1

    x, _ = spla.gmres(A, b, M=M, rtol=rtol, atol=0.0, restart=max_iterations, maxiter=1,
                      callback=tick, callback_type="pr_norm")
    norm_b = np.linalg.norm(b)
    if not np.all(np.isfinite(x)) or np.linalg.norm(b - matvec(x)) > rtol * max(norm_b, 1e-300):
        return None, count[0]
    return x, count[0]


class LinearSolverError(RuntimeError):
    """The factorization or the solve failed (singular matrix, solver error)."""


class DirectSolver:
    """Factor-and-solve for a fixed pattern; ``kind`` is "pardiso" or "superlu"."""

    def __init__(self, kind: str, symmetric: bool) -> None:
        self.kind = kind
        self.symmetric = symmetric
        self._analysed = False
        self._lu = None
        self._A = None
        self._indptr = None
        self.factorized = False  # a numerical factorization is held (for reuse)
        self.analysis_s = 0.0  # time of the one-off symbolic analysis (pardiso phase 11)
        if kind == "pardiso":
            from pypardiso import PyPardisoSolver

            self._pardiso = PyPardisoSolver(mtype=-2 if symmetric else 11)
            p = self._pardiso
            # the fastest settings measured on sphere tangents (docs/fea.md, solver notes)
            p.set_iparm(1, 1)  # user-set iparm
            p.set_iparm(2, 2)  # METIS nested dissection ordering
            p.set_iparm(8, 0)  # iterative refinement: automatic (2 steps if perturbed)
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
            self.factorized = True
            return
        if self._A is None or A.indptr is not self._indptr:
            # pardiso takes 1-based int32 structure: convert once per pattern, not per call
            self._ia = (A.indptr + 1).astype(np.int32)
            self._ja = (A.indices + 1).astype(np.int32)
            self._indptr = A.indptr
        # own copy of the values: the assembly may reuse its buffer, and a reused
        # factorization's solves (phase 33, its refinement steps) need the factorized matrix
        self._A = sp.csr_matrix((A.data.copy(), A.indices, A.indptr), shape=A.shape)
        if not self._analysed:
            t0 = time.perf_counter()
            self._call(11, np.zeros(A.shape[0]))
            self.analysis_s += time.perf_counter() - t0
            self._analysed = True
        self.factorized = False
        self._call(22, np.zeros(A.shape[0]))
        self.factorized = True

    def solve(self, b: np.ndarray) -> np.ndarray:
        """Solve with the factorization held (the matrix last factorized)."""
        if self.kind == "superlu":
            x = self._lu.solve(b)
        else:
            x = self._call(33, np.asarray(b, dtype=float))  # self._A: the factorized matrix
        if not np.all(np.isfinite(x)):
            raise LinearSolverError(f"{self.description}: the solution contains NaN/inf")
        return x

    def _call(self, phase: int, b: np.ndarray) -> np.ndarray:
        """One pardiso phase on the current matrix (pypardiso's state and library; our own
        call so the structure arrays are not re-converted every time)."""
        p = self._pardiso
        A = self._A
        b = np.asfortranarray(b, dtype=float)
        x = np.zeros_like(b)
        error = ctypes.c_int32(0)
        i32, f64 = ctypes.POINTER(ctypes.c_int32), ctypes.POINTER(ctypes.c_double)
        mkl = p.libmkl
        before = mkl.MKL_Set_Num_Threads_Local(
            ctypes.c_int(1 if A.shape[0] < SINGLE_THREAD_BELOW else 0))
        try:
            p._mkl_pardiso(
                p.pt.ctypes.data_as(ctypes.POINTER(p._pt_type[0])),
                ctypes.byref(ctypes.c_int32(1)), ctypes.byref(ctypes.c_int32(1)),
                ctypes.byref(ctypes.c_int32(p.mtype)), ctypes.byref(ctypes.c_int32(phase)),
                ctypes.byref(ctypes.c_int32(A.shape[0])), A.data.ctypes.data_as(f64),
                self._ia.ctypes.data_as(i32), self._ja.ctypes.data_as(i32),
                p.perm.ctypes.data_as(i32),
                ctypes.byref(ctypes.c_int32(1 if b.ndim == 1 else b.shape[1])),
                p.iparm.ctypes.data_as(i32), ctypes.byref(ctypes.c_int32(p.msglvl)),
                b.ctypes.data_as(f64), x.ctypes.data_as(f64), ctypes.byref(error))
        finally:
            mkl.MKL_Set_Num_Threads_Local(ctypes.c_int(before))
        if error.value != 0:
            raise LinearSolverError(f"pardiso phase {phase}: error {error.value}")
        return np.ascontiguousarray(x)

    def release(self) -> None:
        if self.kind == "pardiso" and self._analysed:
            with contextlib.suppress(LinearSolverError):
                self._call(-1, np.zeros(self._A.shape[0]))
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

