"""Patch tests on distorted (and curved isoparametric) P2 meshes.

1. Consistency: for any affine field u = G X the stress is uniform, so the assembled internal
   force vanishes at every interior dof (to round-off), for the displacement and the mixed
   formulations, 2D and 3D.
2. A homogeneous stretch imposed through boundary conditions is reproduced exactly (the
   computed interior displacements are the linear field).
"""

import numpy as np
import pytest
import skfem

from fea import Fixed, Job, Problem, Region, solve
from fea.materials import YeohMaterial
from fea.system import System
from tests.fea._core_meshes import box_region


def _curved(region: Region, seed: int = 2) -> Region:
    """Also move the interior mid-edge nodes: curved isoparametric elements."""
    mesh = region.mesh
    rng = np.random.default_rng(seed)
    p = mesh.doflocs.copy()
    interior = np.all((p > 1e-9) & (p < 1 - 1e-9), axis=0)
    interior[: mesh.nvertices] = False
    p[:, interior] += 0.02 * rng.uniform(-1, 1, (p.shape[0], interior.sum()))
    region.mesh = type(mesh)(p, mesh.t)
    return region


def _region(dim: int, curved: bool, n: int = 3, distort: float = 0.3) -> Region:
    region = box_region(n, dim, "3d" if dim == 3 else "plane_strain", distort=distort)
    return _curved(region) if curved else region


# 3D curved tets need quadrature order >= 3 for exactness (the integrand grad(phi) det(dX/dxi)
# is cubic); the default 4-point rule is exact for straight-edged tets.
CASES = [(2, True, None), (3, False, None), (3, True, 5)]


@pytest.mark.parametrize(("dim", "curved", "order"), CASES)
@pytest.mark.parametrize("bulk", [None, 0.5])
def test_affine_field_is_in_equilibrium_at_interior_dofs(dim, curved, order, bulk):
    region = _region(dim, curved)
    mat = YeohMaterial(0.011, 0.0002, 1e-5, bulk)
    s = System(Problem(region, {"*": mat}, quadrature_order=order))
    rng = np.random.default_rng(0)
    G = 0.2 * rng.standard_normal((dim, dim))
    F = np.eye(dim) + G
    if bulk is None:  # exactly isochoric affine field for the incompressible case
        F = F / np.linalg.det(F) ** (1 / dim) if dim == 3 else F / np.sqrt(np.linalg.det(F))
        G = F - np.eye(dim)
    X = s.basis_u.doflocs
    x = np.zeros(s.n)
    u = np.einsum("ij,jn->in", G, X)  # doflocs repeat per component
    comp = np.arange(s.n_u) % dim
    x[: s.n_u] = u[comp, np.arange(s.n_u)]
    # mixed: the uniform pressure -K (J-1) (0 if incompressible)
    J = np.linalg.det(F)
    if s.mixed and bulk is not None:
        x[s.n_u :] = -bulk * (J - 1.0)
    ev = s.evaluate(x, 0.0, False)
    boundary = np.unique(s.basis_u.get_dofs(region.mesh.boundary_facets()).all())
    interior = np.setdiff1d(np.arange(s.n_u), boundary)
    scale = np.abs(ev.residual[boundary]).max()
    assert scale > 1e-6  # the boundary carries the tractions of the non-zero stress
    assert np.abs(ev.residual[interior]).max() < 1e-12 * scale
    if s.mixed:
        assert np.abs(ev.residual[s.n_u :]).max() < 1e-12


@pytest.mark.parametrize(("dim", "curved", "order"), CASES)
def test_homogeneous_stretch_reproduced_exactly_on_distorted_mesh(dim, curved, order):
    region = _region(dim, curved, n=2, distort=0.4)
    lam = 1.3
    cons = [Fixed("x0", (0,)), Fixed("y0", (1,)), Fixed("x1", (0,), lam - 1)]
    if dim == 3:
        cons.append(Fixed("z0", (2,)))
    problem = Problem(region, {"*": YeohMaterial(0.011, 0.0002)}, cons,
                      quadrature_order=order)
    sol = solve(problem, Job(steps=2))
    assert sol.converged, sol.message
    u = sol.steps[-1].u
    X = sol.basis_u.doflocs
    comp = np.arange(u.size) % dim
    lateral = lam**-0.5 if dim == 3 else 1 / lam
    stretch = np.array([lam] + [lateral] * (dim - 1))
    expected = (stretch[comp] - 1) * X[comp, np.arange(u.size)]
    assert np.abs(u - expected).max() < 1e-10
    assert isinstance(region.mesh, skfem.MeshTet2 | skfem.MeshTri2)
