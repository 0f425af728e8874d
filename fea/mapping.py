"""Facet bases on curved (isoparametric) quadratic meshes.

scikit-fem finds a facet's quadrature points inside its element by Newton on the inverse
isoparametric map, to an absolute 1e-12 on the 1-norm of the update summed over the
element's points. On curved 0.5 mm elements at 50 mm from the origin, float64 round-off
leaves that update at 1e-14 per coordinate and point, so the sum stalls above 1e-12 and the
basis raises; from its start at X = 0.5, clipped to [0, 1], some thin elements need more than
its 50 iterations. Here Newton starts from the straight corner tetrahedron's inverse and
stops at :data:`INVERSE_MAP_TOL`, still 1e-10 of the element's reference size.
"""

from __future__ import annotations

import numpy as np
import skfem
from skfem.mapping import MappingIsoparametric

#: Newton tolerance of the inverse map (reference coordinates, summed 1-norm per element).
INVERSE_MAP_TOL = 1e-10


class _RoundOffTolerantMapping(MappingIsoparametric):
    def invF(self, x, tind=None, newton_max_iters=50, newton_tol=INVERSE_MAP_TOL):
        """Newton from the straight corner tetrahedron's inverse (close on a mildly curved
        element, where skfem's start at X = 0.5, clipped to [0, 1], can stall)."""
        mesh = self.mesh
        t = mesh.t if tind is None else mesh.t[:, tind]
        p0 = mesh.p[:, t[0]]
        A = np.stack([mesh.p[:, t[k]] - p0 for k in range(1, mesh.t.shape[0])], axis=-1)
        X = np.einsum("eij,jeq->ieq", np.linalg.inv(np.moveaxis(A, 0, 1)), x - p0[:, :, None])
        for _ in range(newton_max_iters):
            dX = np.einsum("ijkl,jkl->ikl", self.invDF(X, tind), x - self.F(X, tind))
            X = X + dX
            if (np.abs(dX).sum(axis=(0, 2)) < newton_tol).all():
                return X
        raise RuntimeError(
            f"inverse isoparametric map: no convergence to {newton_tol:g} in "
            f"{newton_max_iters} Newton iterations (a distorted curved element)")


def facet_basis(mesh: skfem.Mesh, elem: skfem.Element, facets: np.ndarray,
                intorder: int) -> skfem.FacetBasis:
    """``skfem.FacetBasis`` on ``facets``; a curved mesh gets the tolerant inverse map."""
    mapping = None
    if not mesh.affine:
        mapping = _RoundOffTolerantMapping(mesh, mesh.elem(), mesh.bndelem)
    return skfem.FacetBasis(mesh, elem, mapping=mapping, facets=facets, intorder=intorder)
