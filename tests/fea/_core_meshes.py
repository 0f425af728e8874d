"""Small built-in meshes for the solver-core tests (scikit-fem constructors only)."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import skfem

from fea.problem import Region


def tag_facets(mesh: skfem.Mesh, predicate: Callable[[np.ndarray], np.ndarray]) -> np.ndarray:
    """Boundary facets whose VERTICES all satisfy predicate(x) (x: (dim, n))."""
    bf = mesh.boundary_facets()
    verts = mesh.facets[:, bf]
    ok = np.ones(bf.size, dtype=bool)
    for row in verts:
        ok &= predicate(mesh.p[:, row])
    return bf[ok]


def box_region(
    n: int = 2, dim: int = 3, analysis: str = "3d", distort: float = 0.0, seed: int = 0
) -> Region:
    """Unit square/cube, quadratic elements, faces x0, x1, y0, y1 (, z0, z1).

    ``distort`` moves interior vertices randomly (fraction of h) for the patch test.
    """
    axes = [np.linspace(0.0, 1.0, n + 1)] * dim
    lin = skfem.MeshTet.init_tensor(*axes) if dim == 3 else skfem.MeshTri.init_tensor(*axes)
    if distort:
        rng = np.random.default_rng(seed)
        p = lin.p.copy()
        interior = np.all((p > 1e-9) & (p < 1 - 1e-9), axis=0)
        p[:, interior] += distort / n * rng.uniform(-1, 1, (dim, interior.sum()))
        lin = type(lin)(p, lin.t)
    mesh = (skfem.MeshTet2 if dim == 3 else skfem.MeshTri2).from_mesh(lin)
    names = "xyz"
    boundaries = {}
    for i in range(dim):
        boundaries[f"{names[i]}0"] = tag_facets(mesh, lambda x, i=i: np.abs(x[i]) < 1e-9)
        boundaries[f"{names[i]}1"] = tag_facets(mesh, lambda x, i=i: np.abs(x[i] - 1) < 1e-9)
    return Region(mesh, boundaries, {}, analysis)


def ring_region(
    inner: float, outer: float, nr: int, nt: int, analysis: str = "plane_strain"
) -> Region:
    """Quarter annulus a <= rho <= b of MeshTri2 with curved (mapped) mid-edge nodes.

    plane_strain: x = rho cos(t), y = rho sin(t), t in [0, pi/2]; boundaries inner, outer,
    y0 (t = 0) and x0 (t = pi/2). axisymmetric (hemisphere shell, x = r, y = z):
    r = rho sin(t), z = rho cos(t); boundaries inner, outer, axis (t = 0, r = 0) and z0.
    """
    lin = skfem.MeshTri.init_tensor(np.linspace(inner, outer, nr + 1),
                                    np.linspace(0.0, np.pi / 2, nt + 1))
    mesh = skfem.MeshTri2.from_mesh(lin)
    rho, t = mesh.doflocs
    tol = 1e-9
    facets = {
        "inner": tag_facets(mesh, lambda x: np.abs(x[0] - inner) < tol),
        "outer": tag_facets(mesh, lambda x: np.abs(x[0] - outer) < tol),
        "start": tag_facets(mesh, lambda x: np.abs(x[1]) < tol),
        "end": tag_facets(mesh, lambda x: np.abs(x[1] - np.pi / 2) < tol),
    }
    if analysis == "plane_strain":
        xy = np.vstack([rho * np.cos(t), rho * np.sin(t)])
        names = {"start": "y0", "end": "x0"}
    else:
        xy = np.vstack([rho * np.sin(t), rho * np.cos(t)])
        names = {"start": "axis", "end": "z0"}
    mapped = skfem.MeshTri2(xy, mesh.t)
    assert np.array_equal(mapped.facets, mesh.facets)  # same numbering -> tags stay valid
    mesh = mapped
    boundaries = {names.get(k, k): v for k, v in facets.items()}
    return Region(mesh, boundaries, {}, analysis)
