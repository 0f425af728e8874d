"""Rigid bodies by elimination: the tied nodes' dofs become functions of the body's dofs.

``RigidSystem`` wraps a ``fea.system.System`` and presents the Newton solver the same
interface with the unknowns ``[u (P2, tied dofs included but derived), q (bodies), p, wire
stresses, P]``.
Per body the unknowns are the translation c and ``psi = l * phi`` with phi the rotation
vector (R = exp([phi]x), ``fea.rotation``) and l the body's RMS arm, so that the body's
residual rows are forces (N) like the nodal ones: the force test of the Newton solver then
weighs them alike. The tied dofs are ``u_i = c + (R - I) a_i`` with a_i = X_i - X_ref
(``fea.rigid_body``); ``evaluate`` writes them into x in place, so every state the solver
keeps is exactly rigid on the tied nodes, also after a line search or an extrapolation.

Linearisation (spatial rotation increment delta, R -> exp([delta]x) R, b_i = R a_i):

    dx_i = dc - [b_i]x delta,    d2x_i/(d delta_j d delta_k) = 1/2 (e_j x (e_k x b_i) + ...)

so the body's residual is (sum r_i, sum b_i x r_i) minus its external load and the tangent is
E^T K E + G with G_rot = 1/2 (M + M^T) - tr(M) I, M = sum r_i b_i^T (the geometric term of
the rotation's second derivative). In psi the columns and rows are scaled by
S = J_l(phi) / l (the left Jacobian), which solves exactly the spatial Newton system and keeps
it symmetric; the psi update is a first-order retraction, so the rate stays quadratic.

Elimination rather than Lagrange multipliers: the multipliers would add 3 unknowns per tied
node (thousands on a platform face) and make the system a saddle point with zero diagonal
rows; the elimination removes those dofs, adds 6 per body and keeps the tangent's structure
(only rows adjacent to a body get dense body columns).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from fea.linear_solver import SparsePattern
from fea.load_path import check_path, scale
from fea.problem import Problem
from fea.rigid_body import RigidBody, RigidBodyState
from fea.rotation import exp_map, left_jacobian, skew
from fea.system import Evaluation, System, dof_maps

#: body dof indices (into [cx, cy, cz, psi_x, psi_y, psi_z]) and tied displacement
#: components per analysis
ACTIVE = {"3d": (0, 1, 2, 3, 4, 5), "plane_strain": (0, 1, 5), "axisymmetric": (1,)}
TIED_COMPONENTS = {"3d": (0, 1, 2), "plane_strain": (0, 1), "axisymmetric": (0, 1)}
MODES = ("free", "fixed", "rotation", "pose")


def make_system(problem: Problem) -> System | RigidSystem:
    """The system of a problem: wrapped by ``RigidSystem`` if it has rigid bodies."""
    if getattr(problem, "rigid_bodies", None):
        return RigidSystem(problem)
    return System(problem)


@dataclass
class _Body:
    """A validated body with its tied dofs and its place among the unknowns."""

    spec: RigidBody
    tied: np.ndarray  # inner u dofs tied to the body (sorted)
    comp: np.ndarray  # component of each tied dof
    arm: np.ndarray  # (n_tied, 3) a_i = X_i - X_ref of each tied dof's node
    x_ref: np.ndarray  # (3,)
    length: float  # l: RMS arm (mm), the scale of psi
    offset: int  # first wrapper index of its dofs
    active: tuple[int, ...]  # which of the 6 body dofs are unknowns
    prescribed: tuple[int, ...]  # active dofs with prescribed values (positions in active)


class _Pattern:
    """The CSR structure of the eliminated tangent (``SparsePattern.block`` works on it)."""

    def __init__(self, row: np.ndarray, col: np.ndarray, n: int) -> None:
        self.row, self.col, self.n, self.nnz = row, col.astype(np.int32), n, row.size

    block = SparsePattern.block


class _Dirichlet:
    """The inner Dirichlet dofs plus the bodies' prescribed dofs (wrapper numbering)."""

    def __init__(self, inner, body_dofs: np.ndarray, body_values: np.ndarray,
                 body_paths: list) -> None:
        self._inner = inner
        dofs = np.concatenate([inner.dofs, body_dofs]).astype(np.int64)
        self._order = np.argsort(dofs, kind="stable")
        self.dofs = dofs[self._order]
        self._body_values = body_values
        self._body_paths = body_paths

    def values(self, load_factor: float) -> np.ndarray:
        ramp = np.array([scale(p, load_factor) for p in self._body_paths])
        v = np.concatenate([self._inner.values(load_factor), ramp * self._body_values])
        return v[self._order]


class RigidSystem:
    """A ``System`` with rigid bodies eliminated (module doc); the Newton solver's view."""

    def __init__(self, problem: Problem) -> None:
        inner = self.inner = System(problem)
        self.problem = problem
        self.region, self.analysis, self.dim = inner.region, inner.analysis, inner.dim
        self.basis_u, self.basis_p = inner.basis_u, inner.basis_p
        self.cell, self.mf, self.mixed = inner.cell, inner.mf, inner.mixed
        self.formulation, self.n_p, self.vc = inner.formulation, inner.n_p, inner.vc
        for name in ("p_volume", "ramp"):
            if hasattr(inner, name):
                setattr(self, name, getattr(inner, name))
        self.bodies = self._bodies(problem.rigid_bodies)
        self.n_q = sum(len(b.active) for b in self.bodies)
        n_u = inner.n_u
        self.n_u = n_u + self.n_q
        self.n = inner.n + self.n_q
        self.n_vc = inner.n_vc
        # embedded wires' stress unknowns (fea.embedded) sit after p: shifted by the bodies
        self.embedded, self.n_w = inner.embedded, inner.n_w
        self.w0 = inner.w0 + self.n_q
        # inner index -> wrapper index
        self.wmap = np.arange(inner.n)
        self.wmap[n_u:] += self.n_q
        self.tied = np.concatenate([b.tied for b in self.bodies])
        self.held: dict[str, np.ndarray] = {}  # name -> the held values of its active dofs
        self._set_dirichlet()
        self._build_pattern()
        self._target: np.ndarray | None = None
        self.data_size = self.pattern.nnz

    def _set_dirichlet(self) -> None:
        """The prescribed set: the inner constraints, the bodies' prescribed dofs and the
        dofs of the bodies held now (``hold``), with the free and constrained maps."""
        body_dofs, body_values, body_paths = [], [], []
        constant = ((0.0, 1.0), (1.0, 1.0))
        for b in self.bodies:
            held = self.held.get(b.spec.name)
            final = self._final_body_dofs(b) if held is None else held
            for k in (b.prescribed if held is None else range(len(b.active))):
                body_dofs.append(b.offset + k)
                body_values.append(final[k])
                body_paths.append(b.spec.path if held is None else constant)
        self.dirichlet = _Dirichlet(self.inner.dirichlet, np.array(body_dofs, dtype=np.int64),
                                    np.array(body_values, dtype=float), body_paths)
        self.free, self.free_dofs, self.free_map, self.con_map = dof_maps(
            self.n, self.dirichlet.dofs, self.tied)

    # -- stage holds (RigidBody.holds) -----------------------------------------------------
    def hold(self, t: float, x: np.ndarray) -> bool:
        """Hold the bodies whose hold interval starts at or spans load factor t (going up) at
        their pose in x, release the others; True if the prescribed set changed."""
        now = {b.spec.name for b in self.bodies
               if any(t0 <= t + 1e-12 and t < t1 - 1e-12 for t0, t1 in b.spec.holds)}
        if now == set(self.held):
            return False
        # a body held already keeps the pose it was held at; a new one takes x's
        self.held = {b.spec.name: self.held[b.spec.name] if b.spec.name in self.held
                     else x[b.offset : b.offset + len(b.active)].copy()
                     for b in self.bodies if b.spec.name in now}
        self._set_dirichlet()
        self._target, self.data_size = None, self.pattern.nnz  # solver layout: set again
        return True

    # -- passthrough -----------------------------------------------------------------------
    @property
    def keep_surface_data(self) -> bool:
        return self.inner.keep_surface_data

    @keep_surface_data.setter
    def keep_surface_data(self, value: bool) -> None:
        self.inner.keep_surface_data = value

    def pressures(self, load_factor: float, x: np.ndarray) -> dict[str, float]:
        return self.inner.pressures(load_factor, self._inner_x(x))

    def reduce_output(self, target: np.ndarray, size: int) -> None:
        """Return tangents in the layout of ``target`` (see ``System.reduce_output``)."""
        self._target, self.data_size = target, size + 1
        # compose once: the eliminated entries scatter straight into the solver's layout
        self._reduced_pos = (target[self._pos_nn], target[self._pos_aq],
                             target[self._pos_qa], target[self._pos_qq])

    # -- setup -----------------------------------------------------------------------------
    def _bodies(self, specs: list[RigidBody]) -> list[_Body]:
        region, basis = self.region, self.basis_u
        dim, analysis = self.dim, self.analysis
        n_inner_u = self.inner.n_u
        bodies: list[_Body] = []
        owner = np.full(n_inner_u, -1)
        con = np.zeros(n_inner_u, dtype=bool)
        con[self.inner.dirichlet.dofs] = True
        # dofs a constraint holds at zero throughout (may coincide with a body's u_r = 0)
        held_zero = np.zeros(n_inner_u, dtype=bool)
        held_zero[self.inner.dirichlet.dofs] = self.inner.dirichlet.values(1.0) == 0.0
        names: set[str] = set()
        offset = n_inner_u
        for k, rb in enumerate(specs):
            f = f"rigid_bodies[{k}]"
            if not isinstance(rb, RigidBody):
                raise ValueError(f"{f} = {rb!r} is not allowed: a RigidBody")
            if not rb.name or rb.name in names:
                raise ValueError(f"{f}.name = {rb.name!r} is not allowed: a unique, non-empty name")
            names.add(rb.name)
            if rb.mode not in MODES:
                raise ValueError(f"{f}.mode = {rb.mode!r} is not allowed: one of {MODES}")
            if not rb.boundaries:
                raise ValueError(f"{f}.boundaries = () is not allowed: at least one boundary")
            check_path(rb.path, f"{f}.path")
            if (rb.path is not None and rb.mode != "free" and rb.path[-1][1] == 0.0
                    and any(v != 0.0 for _, v in rb.path)):
                # the solver decides from the final values whether a motion is prescribed
                raise ValueError(f"{f}.path = {rb.path!r} is not allowed: a prescribed "
                                 "body's path must not end at 0 after moving")
            if rb.holds and rb.mode != "free":
                raise ValueError(f"{f}.holds = {rb.holds!r} is not allowed: only a free body "
                                 f"is held by a stage (mode = {rb.mode!r})")
            ends = [v for h in rb.holds for v in (h if len(h) == 2 else (np.nan, np.nan))]
            if rb.holds and not (all(np.isfinite(ends)) and ends[0] >= 0.0 and ends[-1] <= 1.0
                                 and all(hi > lo for lo, hi in itertools.pairwise(ends))):
                raise ValueError(f"{f}.holds = {rb.holds!r} is not allowed: disjoint "
                                 "intervals (t0, t1) rising within [0, 1]")
            if rb.sliding and analysis != "axisymmetric":
                raise ValueError(f"{f}.sliding = True is not allowed: axisymmetric bodies only")
            comps = (1,) if rb.sliding else TIED_COMPONENTS[analysis]
            vectors = {"reference_point_mm": rb.reference_point_mm,
                       "rotation_vector_rad": rb.rotation_vector_rad,
                       "translation_mm": rb.translation_mm, "force_n": rb.force_n,
                       "moment_nmm": rb.moment_nmm}
            for key, v in vectors.items():
                a = np.asarray(v, dtype=float)
                if a.shape != (3,) or not np.isfinite(a).all():
                    raise ValueError(f"{f}.{key} = {v!r} is not allowed: 3 finite numbers")
            active = ACTIVE[analysis]
            for key in ("rotation_vector_rad", "translation_mm", "force_n", "moment_nmm"):
                full = np.zeros(6)
                base = 0 if key in ("translation_mm", "force_n") else 3
                full[base : base + 3] = vectors[key]
                unused = [i for i in range(base, base + 3) if i not in active and full[i] != 0]
                if unused:
                    raise ValueError(
                        f"{f}.{key} = {vectors[key]!r} is not allowed in a {analysis} analysis: "
                        f"only components {[i - base for i in active if base <= i < base + 3]} "
                        "may be nonzero")
            dofs = []
            for name in rb.boundaries:
                if name not in region.boundaries:
                    raise ValueError(
                        f"{f}.boundaries = {list(rb.boundaries)!r} is not allowed: {name!r} is "
                        f"not a boundary of the region (available: {sorted(region.boundaries)})")
                facets = np.asarray(region.boundaries[name], dtype=np.int64)
                if facets.size == 0:
                    raise ValueError(f"{f}.boundaries: {name!r} has no facets")
                dofs.append(basis.get_dofs(facets).all())
            nodes = np.unique(np.concatenate(dofs) // dim)
            tied = (dim * nodes[:, None] + np.array(comps)[None, :]).ravel()
            if analysis == "axisymmetric":  # the body holds u_r = 0 as a zero Fixed does
                tied = tied[~((tied % dim == 0) & held_zero[tied])]
            if con[tied].any():
                raise ValueError(
                    f"{f}.boundaries = {list(rb.boundaries)!r} is not allowed: some of its "
                    "tied dofs are also prescribed by a constraint")
            if (owner[tied] >= 0).any():
                other = specs[int(owner[tied][owner[tied] >= 0][0])].name
                raise ValueError(
                    f"{f}.boundaries = {list(rb.boundaries)!r} is not allowed: it shares nodes "
                    f"with rigid body {other!r}")
            owner[tied] = k
            x_ref = np.asarray(rb.reference_point_mm, dtype=float)
            X = np.zeros((tied.size, 3))
            X[:, :dim] = basis.doflocs[:, tied].T
            arm = X - x_ref
            if dim == 2:
                arm[:, 2] = 0.0
            length = float(np.sqrt(np.mean(np.sum(arm**2, axis=1))))
            length = length if length > 0.0 else 1.0
            prescribed = {"free": (), "fixed": tuple(range(len(active))),
                          "pose": tuple(range(len(active))),
                          "rotation": tuple(i for i, a in enumerate(active) if a >= 3)}[rb.mode]
            bodies.append(_Body(rb, tied, tied % dim, arm, x_ref, length, offset, active,
                                prescribed))
            offset += len(active)
        return bodies

    @staticmethod
    def _final_body_dofs(b: _Body) -> np.ndarray:
        """The prescribed final values of a body's active dofs (c in mm, psi = l phi)."""
        full = np.concatenate([np.asarray(b.spec.translation_mm, float),
                               b.length * np.asarray(b.spec.rotation_vector_rad, float)])
        if b.spec.mode == "fixed":
            full[:] = 0.0
        return full[list(b.active)]

    def _build_pattern(self) -> None:
        """Structure: the inner pattern without tied rows/columns, plus dense body columns on
        the rows adjacent to a body, and dense body-body blocks. Built in O(nnz) from the
        inner CSR (its rows are sorted and ``wmap`` keeps the order; the body columns sit
        between the u and the p columns)."""
        inner = self.inner
        pat = inner.pattern
        n_in, nu_in, n_q = inner.n, inner.n_u, self.n_q
        tied = np.zeros(n_in, dtype=bool)
        tied[self.tied] = True
        row, col = pat.row, pat.col
        keep = ~tied[row]
        keep &= ~tied[col]
        self._sel_nn = np.flatnonzero(keep)
        del keep
        k_row = row[self._sel_nn]
        k_col = col[self._sel_nn]
        adj = np.zeros(n_in, dtype=bool)
        adj[row[tied[col] & ~tied[row]]] = True
        adjacent = np.flatnonzero(adj)
        self._adjacent = adjacent
        count_nn = np.bincount(k_row, minlength=n_in)
        before_q = np.bincount(k_row[k_col < nu_in], minlength=n_in)  # u columns per row
        counts = np.zeros(self.n, dtype=np.int64)
        counts[self.wmap] = count_nn + n_q * adj
        q_rows = np.arange(nu_in, nu_in + n_q)
        counts[q_rows] = adjacent.size + n_q
        indptr = np.concatenate(([0], np.cumsum(counts)))
        nnz = int(indptr[-1])
        first = np.concatenate(([0], np.cumsum(count_nn)))[:-1]  # first kept entry per row
        rank = np.arange(k_row.size) - first[k_row]
        pos_nn = indptr[self.wmap[k_row]] + rank + n_q * (adj[k_row] & (k_col >= nu_in))
        w_col = np.empty(nnz, dtype=np.int32)
        w_col[pos_nn] = self.wmap[k_col]
        self._pos_nn = pos_nn
        del rank, k_row, k_col, first
        j = np.arange(n_q)
        pos_aq = indptr[self.wmap[adjacent]][:, None] + before_q[adjacent][:, None] + j
        w_col[pos_aq] = q_rows[None, :]
        adj_u = int(np.count_nonzero(adjacent < nu_in))
        k = np.arange(adjacent.size)
        pos_qa = indptr[q_rows][:, None] + k[None, :] + n_q * (adjacent >= nu_in)[None, :]
        w_col[pos_qa] = self.wmap[adjacent][None, :]
        pos_qq = indptr[q_rows][:, None] + adj_u + j[None, :]
        w_col[pos_qq] = q_rows[None, :]
        self._pos_aq, self._pos_qa, self._pos_qq = pos_aq, pos_qa, pos_qq
        # int32 index arrays: at ~1e8 entries each int64 copy would cost another 0.8 GB
        small = np.int32 if max(nnz, pat.nnz) < 2**31 else np.int64
        self._sel_nn = self._sel_nn.astype(small)
        self._pos_nn = self._pos_nn.astype(small)
        w_row = np.repeat(np.arange(self.n, dtype=np.int32), counts)
        self.pattern = _Pattern(w_row, w_col, self.n)
        self.indptr = indptr
        a_map = np.full(n_in, -1)
        a_map[adjacent] = np.arange(adjacent.size)
        t_map = np.full(n_in, -1)
        t_map[self.tied] = np.arange(self.tied.size)
        self._k_at = pat.block(a_map, t_map)
        self._k_ta = pat.block(t_map, a_map)  # not K_at^T: follower loads are unsymmetric
        self._k_tt = pat.block(t_map, t_map)

    # -- kinematics ------------------------------------------------------------------------
    def body_pose(self, b: _Body, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(c (3,), phi (3,)) of body b in state x."""
        full = np.zeros(6)
        full[list(b.active)] = x[b.offset : b.offset + len(b.active)]
        return full[:3], full[3:] / b.length

    def _inner_x(self, x: np.ndarray) -> np.ndarray:
        return x[self.wmap]

    def _place(self, x: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
        """Write the tied dofs of x from the bodies' dofs (in place); per body (b_i, S)."""
        out = []
        for b in self.bodies:
            c, phi = self.body_pose(b, x)
            R = exp_map(phi)
            arms = b.arm @ R.T  # b_i = R a_i
            disp = c + arms - b.arm
            x[b.tied] = disp[np.arange(b.tied.size), b.comp]
            S = np.eye(6)
            S[3:, 3:] = left_jacobian(phi) / b.length
            out.append((arms, S))
        return out

    def _jacobian(self, b: _Body, arms: np.ndarray, S: np.ndarray) -> np.ndarray:
        """d(tied dofs)/d(active body dofs), (n_tied, n_active)."""
        E = np.zeros((b.tied.size, 6))
        idx = np.arange(b.tied.size)
        E[idx, b.comp] = 1.0
        E[:, 3:] = -skew(arms)[idx, b.comp, :]
        return (E @ S)[:, list(b.active)]

    # -- evaluation ------------------------------------------------------------------------
    def evaluate(self, x: np.ndarray, load_factor: float, tangent: bool) -> Evaluation:
        """Residual and tangent in the eliminated unknowns; writes x's tied dofs (module doc)."""
        geo = self._place(x)
        ev = self.inner.evaluate(self._inner_x(x), load_factor, tangent)
        if not np.isfinite(ev.residual).all():
            return Evaluation(np.full(self.n, np.nan), None, ev.min_det_f, ev.worst_element,
                              np.nan, {})
        r = np.zeros(self.n)
        r[self.wmap] = ev.residual
        external = np.zeros(self.n_u)
        external[: self.inner.n_u] = ev.external
        jac, geometric, states = [], [], {}
        load_sq = 0.0
        for b, (arms, S) in zip(self.bodies, geo, strict=True):
            J = self._jacobian(b, arms, S)
            r_t = ev.residual[b.tied]
            w_ext = scale(b.spec.path, load_factor) * np.concatenate(
                [np.asarray(b.spec.force_n, float), np.asarray(b.spec.moment_nmm, float)])
            gen_ext = (S.T @ w_ext)[list(b.active)]
            sl = slice(b.offset, b.offset + len(b.active))
            r[sl] = J.T @ r_t - gen_ext
            external[sl] = gen_ext
            load_sq += float(w_ext @ w_ext)
            jac.append(J)
            if tangent:
                geometric.append(self._geometric(b, arms, S, r_t, w_ext[3:]))
            states[b.spec.name] = self._state(b, x, arms, r_t, w_ext)
        data = None
        if tangent:
            data = self._reduce(ev.data, jac, geometric, self._target is not None)
        surface = None
        if ev.surface_data is not None:
            moments = [self._geometric(b, arms, S, np.zeros(b.tied.size),
                                       scale(b.spec.path, load_factor)
                                       * np.asarray(b.spec.moment_nmm, float))
                       for b, (arms, S) in zip(self.bodies, geo, strict=True)]
            surface = self._reduce(ev.surface_data, jac, moments)
        return Evaluation(r, data, ev.min_det_f, ev.worst_element,
                          float(np.sqrt(ev.external_norm**2 + load_sq)), ev.volumes,
                          surface, external, rigid_bodies=states, max_det_f=ev.max_det_f,
                          contact=ev.contact)

    def _geometric(self, b: _Body, arms: np.ndarray, S: np.ndarray, r_t: np.ndarray,
                   moment: np.ndarray) -> np.ndarray:
        """S^T G S on the active dofs: G_rot = 1/2 (M + M^T) - tr(M) I, M = sum r_i b_i^T,
        minus 1/2 [m]x for the external moment m (fixed in space, so not conservative)."""
        M = np.zeros((3, 3))
        np.add.at(M, b.comp, r_t[:, None] * arms)  # row = force component, col = arm
        G = np.zeros((6, 6))
        G[3:, 3:] = 0.5 * (M + M.T) - np.trace(M) * np.eye(3) - 0.5 * skew(moment)
        act = list(b.active)
        return (S.T @ G @ S)[np.ix_(act, act)]

    def _reduce(self, data: np.ndarray, jac: list[np.ndarray],
                geometric: list[np.ndarray] | None, reduced: bool = False) -> np.ndarray:
        """Eliminated tangent data in ``self.pattern``'s layout from the inner full data, or
        (``reduced``) in the solver's layout set by ``reduce_output``."""
        if reduced:
            pos_nn, pos_aq, pos_qa, pos_qq = self._reduced_pos
            out = np.zeros(self.data_size)
        else:
            pos_nn, pos_aq, pos_qa, pos_qq = (self._pos_nn, self._pos_aq, self._pos_qa,
                                              self._pos_qq)
            out = np.zeros(self.pattern.nnz)
        out[pos_nn] = data[self._sel_nn]
        B = np.zeros((self.tied.size, self.n_q))
        t0 = 0
        for b, J in zip(self.bodies, jac, strict=True):
            q0 = b.offset - self.inner.n_u
            B[t0 : t0 + b.tied.size, q0 : q0 + J.shape[1]] = J
            t0 += b.tied.size
        k_aq = self._k_at.matrix(data) @ B  # (adjacent, n_q)
        out[pos_aq] = k_aq
        out[pos_qa] = (self._k_ta.matrix(data).T @ B).T
        k_qq = B.T @ (self._k_tt.matrix(data) @ B)
        if geometric is not None:
            for b, G in zip(self.bodies, geometric, strict=True):
                q0 = b.offset - self.inner.n_u
                k_qq[q0 : q0 + G.shape[0], q0 : q0 + G.shape[0]] += G
        out[pos_qq] = k_qq
        if reduced:
            out[-1] = 0.0  # the dump slot of dropped entries
        return out

    def matrix(self, data: np.ndarray):
        """The whole eliminated tangent as CSR (for tests and diagnostics)."""
        import scipy.sparse as sp

        m = sp.csr_matrix((data[: self.pattern.nnz], self.pattern.col, self.indptr),
                          shape=(self.n, self.n))
        return m

    def _state(self, b: _Body, x: np.ndarray, arms: np.ndarray, r_t: np.ndarray,
               w_ext: np.ndarray) -> RigidBodyState:
        c, phi = self.body_pose(b, x)
        f = np.zeros((b.tied.size, 3))
        f[np.arange(b.tied.size), b.comp] = r_t
        # per node: the tied dofs of one node share its arm
        force = f.sum(axis=0) - w_ext[:3]
        # a node's tied dofs share its arm, so the per-dof cross products sum to its moment
        moment = np.cross(arms, f).sum(axis=0) - w_ext[3:]
        if self.analysis == "axisymmetric":  # a ring's radial forces have no resultant
            force[0] = 0.0
            moment = np.zeros(3)
        R = exp_map(phi)
        return RigidBodyState(c.copy(), R, phi.copy(), b.x_ref + c, force, moment,
                              self.analysis, held=b.spec.name in self.held)
