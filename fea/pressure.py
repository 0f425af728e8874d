"""Follower pressure on the deformed surface and the enclosed cavity volume, with derivatives.

On the current surface the traction of a cavity pressure p is ``t = -p n da`` with n the
outward normal of the solid. Pulled back with Nanson's formula ``n da = cof(F) N dA``
(``cof F = J F^-T``), the external force is ``f_ext = -p f_p(u)`` with the unit-pressure load

    f_p[a, c] = integral phi_a (cof F N)_c dA        (N / MPa)

and the residual ``R = f_int + p f_p``. Its consistent tangent (the "load stiffness") is
``p df_p/du`` with ``d(cof F N)_c / dF_kL = J [H_kL (H N)_c - H_cL (H N)_k]`` (H = F^-T);
cof(F) N only involves the surface-tangential derivatives of x, so the element gradient at
the facet points is exact for it. In 2D, F is embedded in 3D (plane strain F33 = 1, area per
unit thickness; axisymmetric F33 = r / R and dA = 2 pi R dS, the full ring).

Cavity volume (mm^3; plane strain: mm^2 per unit thickness), by the divergence theorem on
the deformed wall with the cavity's outward normal -n:

* 3D: ``V = -1/3 integral x . n da`` (closure by symmetry planes through the origin);
* plane strain: ``V = -1/2 integral x . n da`` (closure by symmetry lines through the origin);
* axisymmetric: ``V = -integral pi r^2 n_r ds = -1/2 integral r (cof F N)_r dA`` (closure by
  the axis and any planes z = const).

For such closures ``dV/du = -f_p``: the pressure load is the derivative of the potential
``-p V`` (conservative), so its load stiffness is symmetric once assembled. For an open
surface whose edge moves, it is not (``fea.linear_solver`` then uses the unsymmetric mode).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import skfem

from fea import mapping
from fea.constitution import invariants
from fea.forms import PointData, deformation_gradient, displacement, point_data, virtual_contract
from fea.problem import Analysis, Region


def facet_intorder(mesh: skfem.Mesh) -> int:
    """Facet quadrature exact for the P2 surface integrands (degree 4 in 3D, 5 in 2D)."""
    return 4 if mesh.dim() == 3 else 6


@dataclass
class SurfaceTerms:
    """Surface quantities of one boundary at the current state (per facet, local dofs a, c).

    Attributes:
        load: f_p per facet, (f, a, c) (N/MPa).
        load_tangent: df_p/du, (f, a, c, b, d) or None.
        volume: enclosed volume (mm^3).
        volume_gradient: dV/du per facet, (f, a, c) or None.
    """

    load: np.ndarray
    load_tangent: np.ndarray | None
    volume: float
    volume_gradient: np.ndarray | None


def _embed(v: np.ndarray) -> np.ndarray:
    """Pad a (..., dim) vector field to 3 components."""
    if v.shape[-1] == 3:
        return v
    out = np.zeros((*v.shape[:-1], 3))
    out[..., : v.shape[-1]] = v
    return out


def volume_mask(analysis: Analysis) -> tuple[float, np.ndarray]:
    """(kappa, mask) of V = -kappa integral (mask * x) . cof(F) N dA for each analysis."""
    if analysis == "3d":
        return 1.0 / 3.0, np.array([1.0, 1.0, 1.0])
    if analysis == "plane_strain":
        return 0.5, np.array([1.0, 1.0, 0.0])
    return 0.5, np.array([1.0, 0.0, 0.0])


def surface_terms(
    pd: PointData, u: np.ndarray, analysis: Analysis, tangent: bool, volume_derivative: bool
) -> SurfaceTerms:
    """Unit-pressure load, its tangent, the enclosed volume and dV/du on one boundary."""
    dim = pd.dim
    F = deformation_gradient(pd, u)
    J, H, _ = invariants(F)
    N = _embed(pd.normal)
    HN = np.einsum("eqij,eqj->eqi", H, N)
    n = J[..., None] * HN  # cof(F) N, (e, q, 3)
    wphi = pd.value * pd.weight[..., None]
    load = np.einsum("eqa,eqc->eac", wphi, n[..., :dim])
    D = None
    if tangent or volume_derivative:
        # D[c, k, L] = d(cof F N)_c / dF_kL
        D = J[..., None, None, None] * (
            H[..., None, :, :] * HN[..., :, None, None]
            - np.einsum("eqcL,eqk->eqckL", H, HN)
        )
    load_tangent = None
    if tangent:
        dn = virtual_contract(pd, D[:, :, :dim])  # (e, q, c, b, d)
        load_tangent = np.einsum("eqa,eqcbd->eacbd", wphi, dn)
    kappa, mask = volume_mask(analysis)
    x = _embed(pd.X + displacement(pd, u)) * mask
    volume = -kappa * float(np.einsum("eqi,eqi,eq->", x, n, pd.weight))
    volume_gradient = None
    if volume_derivative:
        direct = np.einsum("eqa,eqc->eac", wphi, (n * mask)[..., :dim])
        xD = np.einsum("eqc,eqckL->eqkL", x, D)
        through_F = np.einsum("eqac,eq->eac", virtual_contract(pd, xD), pd.weight)
        volume_gradient = -kappa * (direct + through_F)
    return SurfaceTerms(load, load_tangent, volume, volume_gradient)


def facet_basis(region: Region, boundary: str, basis_u: skfem.CellBasis) -> skfem.FacetBasis:
    """Vector P2 FacetBasis on a named boundary (ValueError if the name is unknown)."""
    if boundary not in region.boundaries:
        raise ValueError(
            f"boundary {boundary!r} is not allowed: not a boundary of the region "
            f"(available: {sorted(region.boundaries)})"
        )
    facets = np.asarray(region.boundaries[boundary], dtype=np.int64)
    return mapping.facet_basis(region.mesh, basis_u.elem, facets, facet_intorder(region.mesh))


def enclosed_volume(
    region: Region, boundary: str, u: np.ndarray | None, basis_u: skfem.CellBasis
) -> float:
    """Volume (mm^3) enclosed by a boundary surface on the deformed configuration x = X + u
    (``u=None``: undeformed), by the divergence theorem with n the solid's outward normal (so
    the cavity's outward normal is -n):

    * 3D: V = -1/3 integral x . n da, closed by symmetry planes through the origin;
    * plane strain: A = -1/2 integral x . n da (mm^2 per unit thickness), closed by symmetry
      lines through the origin;
    * axisymmetric (full 360 degrees): V = -integral pi r^2 n_r ds over the meridian, closed by
      the axis and any planes z = const.

    The closing planes contribute nothing (x . n = 0, resp. n_r = 0 or r = 0 there). Tested on
    a ball, a quarter disc and a hemisphere, and against integral J dV on deformed meshes.
    """
    pd = point_data(facet_basis(region, boundary, basis_u), region.analysis)
    if u is None:
        u = np.zeros(basis_u.N)
    return surface_terms(pd, np.asarray(u, float), region.analysis, False, False).volume
