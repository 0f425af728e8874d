"""Dirichlet constraints (Fixed, Rotation) on the P2 displacement dofs, and reactions.

Global dof numbering of scikit-fem's ``ElementVector(P2)``: dof = dim * node + component (the
"node" being a vertex or a mid-edge/-facet P2 node); ``dof_layout`` checks it.

Reactions of a boundary are the internal minus external force at its nodes (the force the
support exerts on the body), summed: force (dim components: N; plane strain N/mm;
axisymmetric: full ring, F_r sums to the dof sum), and the moment of the nodal forces about
the origin (Fixed) or the rotation point (Rotation) at the DEFORMED node positions:
3D ``[Fx, Fy, Fz, Mx, My, Mz]``, 2D ``[Fx, Fy, Mz]`` (N, N*mm).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import skfem

from fea.problem import Fixed, Region, Rotation


def dof_layout(basis_u: skfem.CellBasis) -> int:
    """Check dof = dim * node + component for the vector basis; return dim."""
    dim = basis_u.mesh.dim()
    ed = basis_u.element_dofs.reshape(-1, dim, basis_u.element_dofs.shape[1])
    if not np.array_equal(ed, dim * (ed[:, :1] // dim) + np.arange(dim)[None, :, None]):
        raise RuntimeError("unexpected scikit-fem vector dof layout (dof != dim*node + c)")
    return dim


def boundary_dofs(region: Region, basis_u: skfem.CellBasis, boundary: str) -> np.ndarray:
    """All displacement dofs (every component) on the facets of ``boundary``."""
    if boundary not in region.boundaries:
        raise ValueError(
            f"constraint boundary {boundary!r} is not allowed: not a boundary of the region "
            f"(available: {sorted(region.boundaries)})"
        )
    facets = np.asarray(region.boundaries[boundary], dtype=np.int64)
    if facets.size == 0:
        raise ValueError(f"constraint boundary {boundary!r} is not allowed: it has no facets")
    return np.unique(basis_u.get_dofs(facets).all())


def rotation_matrix(axis: np.ndarray, angle: float) -> np.ndarray:
    """Rodrigues' rotation matrix about the unit vector ``axis`` by ``angle`` (rad)."""
    k = axis / np.linalg.norm(axis)
    Kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(angle) * Kx + (1 - np.cos(angle)) * (Kx @ Kx)


@dataclass
class DirichletSet:
    """Constrained dofs with values that depend on the load factor."""

    dofs: np.ndarray  # sorted unique constrained dofs
    _parts: list[tuple[np.ndarray, Fixed | Rotation, np.ndarray | None]]  # (dofs, c, X)
    dim: int

    def values(self, load_factor: float) -> np.ndarray:
        """Prescribed displacement (mm) at ``self.dofs`` for the load factor."""
        out = np.zeros(self.dofs.size)
        for dofs, c, X in self._parts:
            where = np.searchsorted(self.dofs, dofs)
            if isinstance(c, Fixed):
                out[where] = load_factor * c.value_mm
            else:
                Rm = rotation_matrix(np.asarray(c.axis, float), load_factor * c.angle_rad)
                rel = X - np.asarray(c.point_mm, float)[: self.dim]
                rel3 = np.zeros((rel.shape[0], 3))
                rel3[:, : self.dim] = rel
                disp = (rel3 @ (Rm - np.eye(3)).T)[:, : self.dim]
                out[where] = disp[np.arange(dofs.size), dofs % self.dim]
        return out


def dirichlet_set(
    region: Region, basis_u: skfem.CellBasis, constraints: list[Fixed | Rotation]
) -> DirichletSet:
    """Collect the constrained dofs, validating every constraint (ValueError names it)."""
    dim = dof_layout(basis_u)
    parts: list[tuple[np.ndarray, Fixed | Rotation, np.ndarray | None]] = []
    for i, c in enumerate(constraints):
        dofs = boundary_dofs(region, basis_u, c.boundary)
        if isinstance(c, Fixed):
            comps = tuple(c.components)
            if not comps or any(k not in range(dim) for k in comps) or len(set(comps)) != len(
                comps
            ):
                raise ValueError(
                    f"constraints[{i}].components = {c.components!r} is not allowed: distinct "
                    f"components in 0..{dim - 1}"
                )
            if not np.isfinite(c.value_mm):
                raise ValueError(f"constraints[{i}].value_mm = {c.value_mm!r} is not allowed")
            dofs = dofs[np.isin(dofs % dim, comps)]
            parts.append((dofs, c, None))
        elif isinstance(c, Rotation):
            axis = np.asarray(c.axis, float)
            if axis.shape != (3,) or not np.isfinite(axis).all() or np.linalg.norm(axis) == 0:
                raise ValueError(
                    f"constraints[{i}].axis = {c.axis!r} is not allowed: a non-zero 3-vector"
                )
            if region.analysis == "axisymmetric":
                raise ValueError(
                    f"constraints[{i}] = Rotation is not allowed in an axisymmetric analysis"
                )
            if dim == 2 and not np.allclose(axis[:2], 0.0):
                raise ValueError(
                    f"constraints[{i}].axis = {c.axis!r} is not allowed in 2D: must be (0, 0, ±1)"
                )
            if len(c.point_mm) != 3 or not np.isfinite(c.angle_rad):
                raise ValueError(
                    f"constraints[{i}] = {c!r} is not allowed: point_mm is a 3-tuple and "
                    "angle_rad finite"
                )
            parts.append((dofs, c, basis_u.doflocs[:, dofs].T))
        else:
            raise ValueError(f"constraints[{i}] = {c!r} is not allowed: Fixed or Rotation")
    all_dofs = (
        np.unique(np.concatenate([p[0] for p in parts])) if parts else np.zeros(0, np.int64)
    )
    ds = DirichletSet(all_dofs, parts, dim)
    _check_consistent(ds, constraints)
    return ds


def _check_consistent(ds: DirichletSet, constraints: list[Fixed | Rotation]) -> None:
    """Dofs shared by two constraints must get the same prescribed values."""
    seen = np.full(ds.dofs.size, np.nan)
    owner = np.full(ds.dofs.size, -1)
    for i, (dofs, _, _) in enumerate(ds._parts):
        single = DirichletSet(ds.dofs, [ds._parts[i]], ds.dim).values(1.0)
        where = np.searchsorted(ds.dofs, dofs)
        old = seen[where]
        clash = ~np.isnan(old) & ~np.isclose(old, single[where], rtol=1e-9, atol=1e-12)
        if clash.any():
            j = owner[where][clash][0]
            raise ValueError(
                f"constraints[{i}] ({constraints[i].boundary!r}) is not allowed: it prescribes "
                f"different displacements than constraints[{j}] ({constraints[j].boundary!r}) "
                "at shared nodes"
            )
        seen[where] = single[where]
        owner[where] = i


def reactions(
    region: Region,
    basis_u: skfem.CellBasis,
    constraints: list[Fixed | Rotation],
    residual_u: np.ndarray,
    u: np.ndarray,
) -> dict[str, np.ndarray]:
    """Force and moment of the support on the body per constrained boundary (module doc)."""
    dim = basis_u.mesh.dim()
    out: dict[str, np.ndarray] = {}
    for c in constraints:
        dofs = boundary_dofs(region, basis_u, c.boundary)
        nodes = np.unique(dofs // dim)
        node_dofs = dim * nodes[:, None] + np.arange(dim)[None, :]
        f = residual_u[node_dofs]
        x = basis_u.doflocs[:, node_dofs[:, 0]].T + u[node_dofs]
        origin = np.asarray(c.point_mm, float)[:dim] if isinstance(c, Rotation) else 0.0
        r = x - origin
        if dim == 3:
            moment = np.cross(r, f).sum(axis=0)
        else:
            moment = np.array([(r[:, 0] * f[:, 1] - r[:, 1] * f[:, 0]).sum()])
        out[c.boundary] = np.concatenate([f.sum(axis=0), moment])
    return out
