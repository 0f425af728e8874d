"""The discrete nonlinear system of a Problem: unknowns, residual and tangent assembly.

Unknowns ``x = [u (P2 vector), p (P1, mixed only), P (volume control only)]``. The residual
and the tangent come from one kinematic evaluation per call; the sparse pattern is built
once (``fea.linear_solver.SparsePattern``) and only values are recomputed.

Formulations (``fea.constitution``): displacement-only ``W_iso + K/2 (J-1)^2``; mixed u/p
Taylor-Hood P2/P1 with ``W_iso - p (J-1) - p^2/(2K)`` (exactly incompressible if 1/K = 0).
Quadrature: tetrahedra ``intorder`` 2 (4 points; DESIGN.md: the 3- and 4-order rules have
negative weights), triangles 4 (6 points).
"""

from __future__ import annotations

import itertools
import os
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field

import numpy as np
import skfem

from fea.constitution import (
    MaterialFields,
    invariants,
    material_fields,
    pressure_coupling,
    volumetric_penalty,
    yeoh_isochoric,
)
from fea.constraints import DirichletSet, dirichlet_set
from fea.contact import ContactTerms
from fea.embedded import embedded_terms
from fea.forms import (
    PointData,
    deformation_gradient,
    element_stiffness,
    integrate,
    point_data,
    virtual_contract,
    work_array,
)
from fea.linear_solver import SparsePattern
from fea.load_path import check_path, scale
from fea.pressure import facet_basis, surface_terms
from fea.problem import Fixed, Pressure, Problem, Region, Rotation
from fea.volume_control import VolumeRamp, border_values

DEFAULT_INTORDER = {2: 4, 3: 2}
#: threads for the cell assembly (numpy's kernels release the GIL) and the mesh size from which
#: they are used
WORKERS = max(1, min(4, len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity")
                     else (os.cpu_count() or 1)))
PARALLEL_MIN_ELEMENTS = 2000
_POOL: tuple[int, ThreadPoolExecutor] | None = None


def _pool() -> ThreadPoolExecutor:
    """The assembly thread pool of this process (a forked child gets its own: the parent's
    worker threads do not exist there)."""
    global _POOL
    if _POOL is None or _POOL[0] != os.getpid():
        _POOL = (os.getpid(),
                 ThreadPoolExecutor(max_workers=WORKERS, thread_name_prefix="fea-assembly"))
    return _POOL[1]


@dataclass
class _Chunk:
    """An element range with views of its point data and its CSR value positions."""

    e0: int
    e1: int
    pd: PointData
    mp: MaterialFields
    positions: np.ndarray
    work: dict = field(default_factory=dict)  # scratch arrays reused between iterations


@dataclass
class _CellTerms:
    min_det_f: float
    worst: int
    r_u: np.ndarray | None
    r_p: np.ndarray | None
    data: np.ndarray | None
    max_det_f: float = float("nan")


@dataclass
class Evaluation:
    """Residual (and tangent data) at one state."""

    residual: np.ndarray  # (n,)
    data: np.ndarray | None  # CSR data of the full tangent in the pattern's order
    min_det_f: float
    worst_element: int
    external_norm: float  # ||f_ext|| (pressure loads) on the u dofs
    volumes: dict[str, float]
    surface_data: np.ndarray | None = None  # the surface terms alone (if keep_surface_data)
    external: np.ndarray | None = None  # f_ext on the u dofs (pressure loads)
    max_det_f: float = float("nan")  # largest J at a quadrature point
    rigid_bodies: dict = field(default_factory=dict)  # name -> RigidBodyState (fea.rigid)
    contact: dict | None = None  # self-contact state (fea.contact.ContactTerms.evaluate)


def _elements(mesh: skfem.Mesh) -> tuple[skfem.Element, skfem.Element]:
    if isinstance(mesh, skfem.MeshTet1 | skfem.MeshTet2):
        return skfem.ElementTetP2(), skfem.ElementTetP1()
    if isinstance(mesh, skfem.MeshTri1 | skfem.MeshTri2):
        return skfem.ElementTriP2(), skfem.ElementTriP1()
    raise ValueError(
        f"region.mesh = {type(mesh).__name__} is not allowed: MeshTet/MeshTet2 (3d) or "
        "MeshTri/MeshTri2 (plane_strain, axisymmetric)"
    )


def _check_tags(region: Region) -> None:
    """Facet / element indices of the region's tags are in range (ValueError names the tag)."""
    mesh = region.mesh
    for kind, tags, count in (("boundaries", region.boundaries, mesh.nfacets),
                              ("subdomains", region.subdomains, mesh.nelements)):
        for name, idx in tags.items():
            idx = np.asarray(idx)
            if idx.ndim != 1 or (idx.size and (not np.issubdtype(idx.dtype, np.integer)
                                               or idx.min() < 0 or idx.max() >= count)):
                raise ValueError(
                    f"region.{kind}[{name!r}] is not allowed: a 1-D array of indices in "
                    f"0..{count - 1}"
                )


def _check_surface(region: Region, name: str, field: str) -> None:
    """A loaded / volume-controlled boundary: non-empty and on the mesh boundary."""
    facets = np.asarray(region.boundaries[name])
    if facets.size == 0:
        raise ValueError(f"{field} = {name!r} is not allowed: the boundary has no facets")
    if not np.isin(facets, region.mesh.boundary_facets()).all():
        raise ValueError(
            f"{field} = {name!r} is not allowed: some of its facets are interior facets"
        )


def validate(problem: Problem) -> None:
    """Cheap checks of a problem definition (ValueError naming the field), before assembly."""
    region = problem.region
    if region.analysis not in ("3d", "plane_strain", "axisymmetric"):
        raise ValueError(
            f"region.analysis = {region.analysis!r} is not allowed: '3d', 'plane_strain' or "
            "'axisymmetric'"
        )
    _elements(region.mesh)
    dim = region.mesh.dim()
    if (dim == 3) != (region.analysis == "3d"):
        raise ValueError(
            f"region.analysis = {region.analysis!r} is not allowed for a {dim}D mesh"
        )
    q = problem.quadrature_order
    if q is not None and (not isinstance(q, int) or not 1 <= q <= 10):
        raise ValueError(f"quadrature_order = {q!r} is not allowed: None or an integer 1..10")
    if problem.formulation not in ("auto", "mixed", "displacement"):
        raise ValueError(
            f"formulation = {problem.formulation!r} is not allowed: 'auto', 'mixed' or "
            "'displacement'"
        )
    _check_tags(region)
    names = set()
    for i, load in enumerate(problem.loads):
        if not isinstance(load, Pressure):
            raise ValueError(f"loads[{i}] = {load!r} is not allowed: a Pressure")
        if load.boundary not in region.boundaries:
            raise ValueError(
                f"loads[{i}].boundary = {load.boundary!r} is not allowed: not a boundary of the "
                f"region (available: {sorted(region.boundaries)})"
            )
        if not np.isfinite(load.pressure_mpa):
            raise ValueError(f"loads[{i}].pressure_mpa = {load.pressure_mpa!r} is not allowed")
        check_path(load.path, f"loads[{i}].path")
        if load.boundary in names:
            raise ValueError(f"loads[{i}].boundary = {load.boundary!r} is loaded twice")
        _check_surface(region, load.boundary, f"loads[{i}].boundary")
        names.add(load.boundary)
    vc = problem.volume_control
    if vc is not None:
        if vc.boundary not in region.boundaries:
            raise ValueError(
                f"volume_control.boundary = {vc.boundary!r} is not allowed: not a boundary of "
                f"the region (available: {sorted(region.boundaries)})"
            )
        if vc.boundary in names:
            raise ValueError(
                f"volume_control.boundary = {vc.boundary!r} is not allowed: it also carries a "
                "Pressure load"
            )
        _check_surface(region, vc.boundary, "volume_control.boundary")
        if (vc.target_volume_mm3 is None) == (vc.target_volume_ratio is None):
            raise ValueError(
                "volume_control is not allowed: give exactly one of target_volume_mm3 and "
                "target_volume_ratio"
            )
        ratio = vc.target_volume_ratio
        if ratio is not None and not (np.isfinite(ratio) and ratio > 0.0):
            raise ValueError(
                f"volume_control.target_volume_ratio = {ratio!r} is not allowed: a finite "
                "number > 0"
            )
    for i, c in enumerate(problem.constraints):
        if not isinstance(c, Fixed | Rotation):
            raise ValueError(f"constraints[{i}] = {c!r} is not allowed: Fixed or Rotation")
        if c.boundary not in region.boundaries:
            raise ValueError(
                f"constraints[{i}].boundary = {c.boundary!r} is not allowed: not a boundary of "
                f"the region (available: {sorted(region.boundaries)})"
            )


def dof_maps(n: int, constrained: np.ndarray, tied: np.ndarray | None = None
             ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(free mask, free dofs, dof -> free index, dof -> constrained index; -1 elsewhere) of
    ``n`` unknowns with ``constrained`` (prescribed) and ``tied`` (eliminated) dofs."""
    free = np.ones(n, dtype=bool)
    free[constrained] = False
    if tied is not None:
        free[tied] = False
    free_map = np.full(n, -1)
    free_map[free] = np.arange(free.sum())
    con_map = np.full(n, -1)
    con_map[constrained] = np.arange(constrained.size)
    return free, np.flatnonzero(free), free_map, con_map


class System:
    """Bases, dof maps, material fields and the assembly of residual and tangent."""

    def __init__(self, problem: Problem) -> None:
        validate(problem)
        self.problem = problem
        region = self.region = problem.region
        mesh = region.mesh
        self.analysis = region.analysis
        self.dim = mesh.dim()
        self.mf = material_fields(problem.materials, region.subdomains, mesh.nelements)
        any_incompressible = bool(self.mf.incompressible.any())
        formulation = problem.formulation
        if formulation == "auto":
            formulation = "mixed" if any_incompressible else "displacement"
        if formulation == "displacement" and any_incompressible:
            raise ValueError(
                "formulation = 'displacement' is not allowed: a material is incompressible "
                "(bulk_modulus_mpa = None) and needs the mixed u/p formulation"
            )
        self.mixed = formulation == "mixed"
        self.formulation = formulation
        order = problem.quadrature_order or DEFAULT_INTORDER[self.dim]
        e2, e1 = _elements(mesh)
        self.basis_u = skfem.CellBasis(mesh, skfem.ElementVector(e2), intorder=order)
        self.cell = point_data(self.basis_u, self.analysis)
        self.n_u = self.basis_u.N
        self.mp = self.mf.at_points()
        # pressure dofs (P1) share the quadrature points of the P2 basis
        self.basis_p = None
        self.n_p = 0
        if self.mixed:
            self.basis_p = skfem.CellBasis(mesh, e1, intorder=order)
            self.psi = np.stack([np.asarray(b[0]) for b in self.basis_p.basis]).transpose(1, 2, 0)
            self.p_dofs = self.basis_p.element_dofs.T + self.n_u  # (e, m)
            self.n_p = self.basis_p.N
            wpsi = self.psi * self.cell.weight[..., None]
            # lumped "volume" of each pressure dof: scale of the constraint residual
            self.p_volume = np.bincount(
                self.p_dofs.ravel() - self.n_u, wpsi.sum(axis=1).ravel(), minlength=self.n_p
            )
        self.dirichlet: DirichletSet = dirichlet_set(region, self.basis_u, problem.constraints)
        # surfaces: pressure loads and the volume-controlled cavity
        self.surfaces: dict[str, PointData] = {}
        for load in problem.loads:
            self.surfaces[load.boundary] = point_data(
                facet_basis(region, load.boundary, self.basis_u), self.analysis
            )
        self.vc = problem.volume_control
        self.n_vc = 0
        if self.vc is not None:
            pd = point_data(facet_basis(region, self.vc.boundary, self.basis_u), self.analysis)
            self.surfaces[self.vc.boundary] = pd
            v0 = surface_terms(pd, np.zeros(self.n_u), self.analysis, False, False).volume
            target = self.vc.target_volume_mm3
            if self.vc.target_volume_ratio is not None:
                target = self.vc.target_volume_ratio * v0
            self.ramp = VolumeRamp(v0, float(target))
            self.n_vc = 1
        # embedded wires (fea.embedded): their stresses are unknowns after the pressure dofs
        self.embedded = embedded_terms(region, problem.reinforcements, self.basis_u)
        self.n_w = 0 if self.embedded is None else self.embedded.n_stress
        self.w0 = self.n_u + self.n_p  # first wire-stress dof
        self.contact = None
        if problem.contacts:
            self.contact = ContactTerms(region, problem.contacts, self.basis_u,
                                        float(2.0 * self.mf.c10.min()))
        self.n = self.n_u + self.n_p + self.n_w + self.n_vc
        self.pattern = self._build_pattern()
        self.data_size = self.pattern.nnz  # length of Evaluation.data (see ``reduce_output``)
        self.reduced = False  # cells scatter only their local upper triangles
        self.keep_surface_data = False  # the Newton solver's symmetry test asks for it once
        self.chunks = self._chunks()
        n_cell_blocks = 4 if self.mixed else 1
        n_all = len(self.pattern.block_start)
        n_contact = 1 if self.contact is not None else 0
        n_blocks = n_all - n_contact - (4 if self.embedded is not None else 0)
        self.surface_positions = self.pattern.positions(list(range(n_cell_blocks, n_blocks)))
        if self.embedded is not None:  # the wires' four blocks, then the contact block
            self.embedded_positions = self.pattern.positions(list(range(n_blocks, n_blocks + 4)))
        if self.contact is not None:
            self.contact_positions = self.pattern.positions([n_all - 1])
        self.free, self.free_dofs, self.free_map, self.con_map = dof_maps(
            self.n, self.dirichlet.dofs)

    # -- pattern ---------------------------------------------------------------------------
    def _local_u(self, pd: PointData) -> np.ndarray:
        return pd.dofs.reshape(pd.dofs.shape[0], -1)

    def _build_pattern(self) -> SparsePattern:
        """Blocks of (row nodes, block size, col nodes, block size) in the values' order."""
        d = self.dim
        n_nodes_u = self.n_u // d
        node_size = [np.full(n_nodes_u, d)]
        if self.mixed:
            node_size.append(np.ones(self.n_p, dtype=np.int64))
        node_size.append(np.ones(self.n_w, dtype=np.int64))
        if self.vc is not None:
            node_size.append(np.ones(1, dtype=np.int64))
        node_size = np.concatenate(node_size).astype(np.int64)
        node_start = np.concatenate(([0], np.cumsum(node_size)[:-1]))
        un = self.cell.dofs[..., 0] // d  # (e, a) displacement nodes
        blocks = [(un, d, un, d)]
        if self.mixed:
            pn = self.p_dofs - self.n_u + n_nodes_u
            blocks += [(un, d, pn, 1), (pn, 1, un, d), (pn, 1, pn, 1)]
        for pd in self.surfaces.values():
            fn = pd.dofs[..., 0] // d
            blocks.append((fn, d, fn, d))
        if self.vc is not None:
            fn = self.surfaces[self.vc.boundary].dofs[..., 0] // d
            last = np.full((fn.shape[0], 1), node_size.size - 1)
            blocks += [(fn, d, last, 1), (last, 1, fn, d), (last[:1], 1, last[:1], 1)]
        if self.embedded is not None:
            blocks += self.embedded.stress_blocks(n_nodes_u + self.n_p)
        if self.contact is not None:
            blocks.append(self.contact.block())
        return SparsePattern(blocks, node_start, node_size)

    def reduce_output(self, target: np.ndarray, size: int) -> None:
        """Assemble tangents straight into the symmetric solver's upper triangle.

        ``target[k]`` is the position in the new data of full-pattern entry k, or ``size``
        for entries it drops (lower triangle, constrained dofs: a dump slot, cut off by the
        caller). The element matrices of the cells are symmetric, so only their local upper
        triangles are scattered, each value to the upper position of its global pair (K_pu
        = K_up^T is dropped: p dofs come after u dofs): half the values per iteration, no
        full-size data, no gather. The surface terms (not symmetric per element) are
        scattered whole through ``target``.
        """
        d = self.dim
        n_a = self.cell.dofs.shape[1] * d
        iu, ju = np.triu_indices(n_a)
        self._triu_u = iu * n_a + ju
        blocks = [0]
        if self.mixed:
            n_m = self.p_dofs.shape[1]
            ip, jp = np.triu_indices(n_m)
            self._triu_p = ip * n_m + jp
            blocks = [0, 1, 3]
        for ch in self.chunks:
            ne = ch.e1 - ch.e0
            gd = self._local_u(ch.pd)  # (e, local u dof) -> global dof
            parts = []
            for b in blocks:
                pos = self.pattern.positions([b], ch.e0, ch.e1)
                if b == 1:  # K_up: all in the upper triangle
                    parts.append(target[pos])
                    continue
                g = gd if b == 0 else self.p_dofs[ch.e0 : ch.e1]
                n = g.shape[1]
                pos = pos.reshape(ne, n, n)
                i, j = np.triu_indices(n)
                upper = np.where(g[:, i] <= g[:, j], pos[:, i, j], pos[:, j, i])
                parts.append(target[upper].ravel())
            ch.positions = np.concatenate(parts)
        self.surface_positions = target[self.surface_positions]
        if self.embedded is not None:
            self.embedded_positions = target[self.embedded_positions]
        if self.contact is not None:
            self.contact_positions = target[self.contact_positions]
        self.data_size = size + 1
        self.reduced = True

    # -- evaluation ------------------------------------------------------------------------
    def pressures(self, load_factor: float, x: np.ndarray) -> dict[str, float]:
        """Current cavity pressure (MPa) per loaded boundary (and the volume-control unknown)."""
        out = {ld.boundary: scale(ld.path, load_factor) * ld.pressure_mpa
               for ld in self.problem.loads}
        if self.vc is not None:
            out[self.vc.boundary] = float(x[-1])
        return out

    def _chunks(self) -> list[_Chunk]:
        """Element ranges evaluated in parallel threads (numpy releases the GIL)."""
        ne = self.region.mesh.nelements
        count = WORKERS if ne >= PARALLEL_MIN_ELEMENTS else 1
        edges = np.linspace(0, ne, count + 1).astype(int)
        cell_blocks = [0, 1, 2, 3] if self.mixed else [0]
        chunks = []
        for e0, e1 in itertools.pairwise(edges):
            c = self.cell
            pd = PointData(c.grad[e0:e1], c.value[e0:e1],
                           None if c.hoop is None else c.hoop[e0:e1], c.weight[e0:e1],
                           c.dofs[e0:e1], c.X[e0:e1], None)
            mp = MaterialFields(*(a[e0:e1] for a in (self.mp.c10, self.mp.c20, self.mp.c30,
                                                     self.mp.inv_bulk)))
            chunks.append(_Chunk(e0, e1, pd, mp, self.pattern.positions(cell_blocks, e0, e1)))
        return chunks

    def _cell_terms(self, x: np.ndarray, ch: _Chunk, tangent: bool) -> _CellTerms:
        """Element residuals and tangent data of one element range."""
        cell, mp = ch.pd, ch.mp
        F = deformation_gradient(cell, x[: self.n_u])
        kin = invariants(F)
        J = kin[0]
        worst = int(np.argmin(J.min(axis=1)))
        min_det_f = float(J[worst].min())
        if not (min_det_f > 0.0 and np.isfinite(F).all()):
            return _CellTerms(min_det_f, ch.e0 + worst, None, None, None)
        _, P, A = yeoh_isochoric(F, mp.c10, mp.c20, mp.c30, tangent, kinematics=kin)
        r_p = None
        values: list[np.ndarray] = []
        if self.mixed:
            psi = self.psi[ch.e0 : ch.e1]
            p = np.einsum("em,eqm->eq", x[self.p_dofs[ch.e0 : ch.e1]], psi)
            _, Pp, vol_terms, dPdp = pressure_coupling(F, p, kinematics=kin)
            P = P + Pp
            wpsi = psi * cell.weight[..., None]
            r_p = np.einsum("eq,eqm->em", -(J - 1.0) - p * mp.inv_bulk, wpsi)
        else:
            _, Pv, vol_terms = volumetric_penalty(F, 1.0 / mp.inv_bulk, kinematics=kin)
            P = P + Pv
        r_u = integrate(cell, virtual_contract(cell, P))
        data = None
        if tangent:
            K_uu = element_stiffness(cell, A.add(*vol_terms), ch.work)
            ne = K_uu.shape[0]
            if self.reduced:
                K_uu = np.take(K_uu.reshape(ne, -1), self._triu_u, axis=1,
                               out=work_array(ch.work, "K_upper", (ne, self._triu_u.size)))
            values.append(K_uu)
            if self.mixed:
                K_up = np.einsum("eqac,eqm->eacm", virtual_contract(cell, dPdp), wpsi)
                K_up = K_up.reshape(ne, -1, K_up.shape[-1])
                K_pp = -np.einsum("eqm,eqn,e->emn", wpsi, psi, mp.inv_bulk[:, 0])
                if self.reduced:
                    values += [K_up, K_pp.reshape(ne, -1)[:, self._triu_p]]
                else:
                    values += [K_up, K_up.transpose(0, 2, 1), K_pp]
            data = self.pattern.partial_data(ch.positions, values, self.data_size,
                                             work_array(ch.work, "values", ch.positions.shape))
        return _CellTerms(min_det_f, ch.e0 + worst, r_u, r_p, data, float(J.max()))

    def evaluate(self, x: np.ndarray, load_factor: float, tangent: bool) -> Evaluation:
        """Residual (and tangent values) at x; ``min_det_f <= 0`` flags an inverted element."""
        u = x[: self.n_u]
        if len(self.chunks) > 1:
            parts = list(_pool().map(lambda ch: self._cell_terms(x, ch, tangent), self.chunks))
        else:
            parts = [self._cell_terms(x, self.chunks[0], tangent)]
        bad = min(parts, key=lambda t: t.min_det_f)
        if not all(t.r_u is not None for t in parts):
            return Evaluation(np.full(self.n, np.nan), None, bad.min_det_f, bad.worst, np.nan, {})
        residual = np.bincount(self._local_u(self.cell).ravel(),
                               np.concatenate([t.r_u for t in parts]).ravel(), minlength=self.n)
        if self.mixed:
            residual += np.bincount(self.p_dofs.ravel(),
                                    np.concatenate([t.r_p for t in parts]).ravel(),
                                    minlength=self.n)
        values: list[np.ndarray] = []
        # surfaces
        pressures = self.pressures(load_factor, x)
        f_ext = np.zeros(self.n_u)
        volumes: dict[str, float] = {}
        vc_name = self.vc.boundary if self.vc is not None else None
        vc_terms = None
        for name, pd in self.surfaces.items():
            is_vc = name == vc_name
            st = surface_terms(pd, u, self.analysis, tangent, is_vc and tangent)
            volumes[name] = st.volume
            lf = self._local_u(pd).ravel()
            f_ext -= pressures[name] * np.bincount(lf, st.load.ravel(), minlength=self.n_u)
            if tangent:
                values.append(pressures[name] * st.load_tangent)
            if is_vc:
                vc_terms = st
        residual[: self.n_u] -= f_ext
        wire_values = None
        if self.embedded is not None:
            w1 = self.w0 + self.n_w
            wire_force, residual[self.w0 : w1], wire_values = self.embedded.mixed(
                u, x[self.w0 : w1], tangent)
            residual[: self.n_u] += wire_force
        contact_values = contact_state = None
        if self.contact is not None:
            r_c, contact_values, contact_state = self.contact.evaluate(u, tangent)
            residual[: self.n_u] += r_c
        if self.vc is not None:
            residual[-1] = self.ramp.target(load_factor) - volumes[vc_name]
            if tangent:
                values += border_values(vc_terms.load, vc_terms.volume_gradient)
        data = surface_data = None
        if tangent:
            data = parts[0].data
            for t in parts[1:]:
                data += t.data
            if values:
                surface_data = self.pattern.partial_data(self.surface_positions, values,
                                                         self.data_size)
                data += surface_data
            if wire_values is not None:
                data += self.pattern.partial_data(self.embedded_positions, wire_values,
                                                  self.data_size)
            if contact_values is not None:  # only the active pairs' blocks
                idx, blocks = contact_values
                pos = self.contact_positions.reshape(-1, self.contact.dofs.shape[1] ** 2)[idx]
                np.add.at(data, pos.ravel(), blocks.ravel())
        return Evaluation(residual, data, bad.min_det_f, bad.worst, float(np.linalg.norm(f_ext)),
                          volumes, surface_data if self.keep_surface_data else None, f_ext,
                          max(t.max_det_f for t in parts), contact=contact_state)
