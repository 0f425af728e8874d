"""Total-Lagrangian weak forms, vectorized over (elements, quadrature points).

Instead of scikit-fem's generic form assembly (slow with 4th-order tensors), the element
residuals and tangents are contracted here with numpy from the shape-function data of a
scikit-fem basis (``basis.basis[i][0].grad``, ``basis.dx``). One kinematic evaluation serves
the residual and the tangent.

Analyses (``fea.problem.Analysis``):

* ``"3d"``: F = I + Grad u (3x3), weight dV.
* ``"plane_strain"``: 2D, F embedded in 3D with F33 = 1; weight dA, i.e. per unit thickness
  (forces in N/mm, areas in mm^2 per mm).
* ``"axisymmetric"``: x = r, y = z, axis at r = 0; F33 = 1 + u_r / R (hoop stretch), and the
  virtual hoop strain dF33 = du_r / R. The weight is the FULL ring, dV = 2 pi R dR dZ, so forces
  and volumes are those of the whole body (reaction force along z in N, cavity volume in mm^3).

The local displacement dofs of an element are indexed (a, c): scalar P2 shape function a and
component c; ``dofs[e, a, c]`` is the global dof. The first Piola stress P_kI is paired with the
virtual gradient of dof (a, c), dF_kI = delta_kc dphi_a/dX_I (plus the hoop term):
``virtual_contract``. Element tangents use the structured form of ``fea.constitution.Tangent``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import skfem

from fea.constitution import Tangent
from fea.problem import Analysis


@dataclass
class PointData:
    """P2 displacement shape-function data at the quadrature points of cells or facets.

    Attributes:
        grad: (e, q, a, dim) reference gradients dphi_a/dX_I (1/mm).
        value: (e, q, a) shape-function values.
        hoop: (e, q, a) phi_a / R for the axisymmetric hoop strain, else None.
        weight: (e, q) integration weights (mm^3, mm^2 per mm, or 2 pi R dA).
        dofs: (e, a, dim) global displacement dofs.
        X: (e, q, dim) reference coordinates of the points (mm).
        normal: (e, q, dim) reference outward unit normal (facets only) or None.
    """

    grad: np.ndarray
    value: np.ndarray
    hoop: np.ndarray | None
    weight: np.ndarray
    dofs: np.ndarray
    X: np.ndarray
    normal: np.ndarray | None

    @property
    def dim(self) -> int:
        return self.grad.shape[-1]


def point_data(basis: skfem.AbstractBasis, analysis: Analysis) -> PointData:
    """Extract the scalar shape-function data of a vector P2 basis (CellBasis or FacetBasis)."""
    dim = basis.mesh.dim()
    nbs = basis.Nbfun // dim
    # ElementVector interleaves components: local dof a*dim + c is component c of function a.
    first = [basis.basis[a * dim][0] for a in range(nbs)]
    grad = np.stack([f.grad[0] for f in first]).transpose(2, 3, 0, 1)
    value = np.stack([np.asarray(f)[0] for f in first]).transpose(1, 2, 0)
    X = np.asarray(basis.global_coordinates()).transpose(1, 2, 0)
    weight = np.asarray(basis.dx, dtype=float)
    hoop = None
    if analysis == "axisymmetric":
        R = X[..., 0]
        if np.any(R <= 0.0):
            raise ValueError(
                "region.mesh is not allowed for an axisymmetric analysis: quadrature points "
                "with r <= 0 (the mesh must lie in x = r >= 0)"
            )
        hoop = value / R[..., None]
        weight = weight * (2.0 * np.pi * R)
    dofs = basis.element_dofs.reshape(nbs, dim, -1).transpose(2, 0, 1)
    normal = None
    if hasattr(basis, "normals"):
        normal = np.asarray(basis.normals).transpose(1, 2, 0)
    return PointData(grad, value, hoop, weight, np.ascontiguousarray(dofs), X, normal)


def deformation_gradient(pd: PointData, u: np.ndarray) -> np.ndarray:
    """F (e, q, 3, 3) at the points from the global displacement vector u (mm)."""
    ue = u[pd.dofs]
    dim = pd.dim
    F = np.zeros((*pd.weight.shape, 3, 3))
    F[..., :dim, :dim] = np.einsum("eac,eqaI->eqcI", ue, pd.grad)
    F[..., 0, 0] += 1.0
    F[..., 1, 1] += 1.0
    F[..., 2, 2] += 1.0
    if pd.hoop is not None:
        F[..., 2, 2] += np.einsum("ea,eqa->eq", ue[..., 0], pd.hoop)
    return F


def displacement(pd: PointData, u: np.ndarray) -> np.ndarray:
    """u (e, q, dim) interpolated at the points."""
    return np.einsum("eac,eqa->eqc", u[pd.dofs], pd.value)


def virtual_contract(pd: PointData, S: np.ndarray) -> np.ndarray:
    """S : dF for every local virtual displacement (a, c).

    S has shape (e, q, ..., 3, 3) (its last two axes pair with F); returns (e, q, ..., a, c)
    = sum_I S_cI dphi_a/dX_I (+ [c = 0] S_33 phi_a / R in axisymmetry).
    """
    dim = pd.dim
    extra = S.ndim - 4
    grad_t = np.swapaxes(pd.grad, -1, -2)  # (e, q, I, a)
    grad_t = grad_t.reshape(grad_t.shape[:2] + (1,) * extra + grad_t.shape[2:])
    out = np.swapaxes(np.matmul(S[..., :dim, :dim], grad_t), -1, -2)
    if pd.hoop is not None:
        hoop = pd.hoop.reshape(pd.hoop.shape[:2] + (1,) * extra + pd.hoop.shape[2:])
        out[..., 0] += hoop * S[..., 2, 2][..., None]
    return out


def integrate(pd: PointData, T: np.ndarray) -> np.ndarray:
    """Sum over the points with the weights: (e, q, ...) -> (e, ...)."""
    return np.einsum("eq...,eq->e...", T, pd.weight)


def _sum_outer(V: np.ndarray, W: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """sum_t V[e, t, i] W[e, t, j] as one batched matrix product -> (e, i, j)."""
    return np.matmul(np.swapaxes(V, 1, 2), W, out=out)


def work_array(work: dict | None, name: str, shape: tuple[int, ...]) -> np.ndarray | None:
    """A reusable scratch array of ``work`` (None: let numpy allocate).

    Reused because large temporaries allocated afresh every Newton iteration are paid again
    in page faults on first touch (measurement: docs/fea.md, solver notes).
    """
    if work is None:
        return None
    a = work.get(name)
    if a is None or a.shape != shape:
        a = work[name] = np.empty(shape)
    return a


def element_stiffness(pd: PointData, tangent: Tangent, work: dict | None = None) -> np.ndarray:
    """K[e, a, c, b, d] = integral dF(a, c) : A : dF(b, d), A in ``Tangent``'s structured form.

    The rank-1 part is a 2x2 quadratic form in vc(F), vc(H) (virtual contractions); I⊠I gives
    delta_cd (grad phi_a . grad phi_b) (+ the hoop-hoop product); H⊙H gives h_ad h_bc with the
    spatial gradients h_a = H grad phi_a (+ hoop-hoop times H33^2). Each is one batched matrix
    product per element over the points.
    """
    dim = pd.dim
    ne, nq, na = pd.value.shape
    n = na * dim
    w = pd.weight
    t = tangent
    vF = virtual_contract(pd, t.F).reshape(ne, nq, n)
    vH = virtual_contract(pd, t.H).reshape(ne, nq, n)
    V = np.concatenate([vF, vH], axis=1)
    Wm = np.concatenate(
        [
            (w * t.ff)[..., None] * vF + (w * t.fh)[..., None] * vH,
            (w * t.fh)[..., None] * vF + (w * t.hh)[..., None] * vH,
        ],
        axis=1,
    )
    K = _sum_outer(V, Wm, work_array(work, "K", (ne, n, n))).reshape(ne, na, dim, na, dim)
    # I⊠I: Gram matrix of the reference gradients on the component diagonal
    Gt = np.swapaxes(pd.grad, 2, 3)  # (e, q, I, a)
    gram = _sum_outer(Gt.reshape(ne, nq * dim, na),
                      (Gt * (w * t.ii)[..., None, None]).reshape(ne, nq * dim, na))
    for c in range(dim):
        K[:, :, c, :, c] += gram
    # H⊙H: h_ad h_bc with h[e, q, a, k] = sum_J H_kJ dphi_a/dX_J
    h = np.matmul(pd.grad, np.swapaxes(t.H[..., :dim, :dim], -1, -2))
    hh = _sum_outer(h.reshape(ne, nq, n), ((w * t.hxh)[..., None, None] * h).reshape(ne, nq, n),
                    work_array(work, "hh", (ne, n, n)))
    K += hh.reshape(ne, na, dim, na, dim).transpose(0, 1, 4, 3, 2)
    if pd.hoop is not None:
        coef = w * (t.ii + t.hxh * t.H[..., 2, 2] ** 2)
        K[:, :, 0, :, 0] += _sum_outer(pd.hoop, coef[..., None] * pd.hoop)
    return K
