"""Embedded reinforcement (fea.embedded) against independent references: central finite
differences of its energy and force, the closed-form energy of a uniformly expanded ring, and
the closed-form composite Lame tube with a hoop ring (a radial spring at r_c)."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.sparse as sp
import skfem

from fea.embedded import OUTSIDE_TOLERANCE, Reinforcement, embedded_terms, locate
from fea.job import Job
from fea.materials import LinearElasticMaterial
from fea.problem import Fixed, Pressure, Problem, Region
from fea.solve import solve
from tests.fea._core_meshes import box_region, tag_facets


def _basis(region: Region) -> skfem.CellBasis:
    e = skfem.ElementTetP2() if region.mesh.dim() == 3 else skfem.ElementTriP2()
    return skfem.CellBasis(region.mesh, skfem.ElementVector(e), intorder=2)


def _helix(turns: float, cells: int, quadratic: bool) -> tuple[np.ndarray, np.ndarray]:
    n = 2 * cells + 1 if quadratic else cells + 1
    s = np.linspace(0.0, 1.0, n)
    pts = np.vstack([0.5 + 0.3 * np.cos(2 * np.pi * turns * s),
                     0.5 + 0.3 * np.sin(2 * np.pi * turns * s), 0.1 + 0.8 * s])
    if quadratic:
        i = np.arange(0, n - 1, 2)
        return pts, np.stack([i, i + 2, i + 1], axis=1)
    i = np.arange(n - 1)
    return pts, np.stack([i, i + 1], axis=1)


def _matrix(term, values: np.ndarray, n: int) -> sp.csr_matrix:
    rows = np.broadcast_to(term.dofs[:, :, :, None, None], values.shape).ravel()
    cols = np.broadcast_to(term.dofs[:, None, None, :, :], values.shape).ravel()
    return sp.coo_matrix((values.ravel(), (rows, cols)), shape=(n, n)).tocsr()


def _check_derivatives(term, n: int, scale: float, seed: int = 0) -> None:
    rng = np.random.default_rng(seed)
    u = scale * rng.standard_normal(n)
    force, values = term.evaluate(u, True)
    K = _matrix(term, values, n)
    for k in range(3):
        d = rng.standard_normal(n)
        h = 1e-6
        de = (term.energy(u + h * d) - term.energy(u - h * d)) / (2 * h)
        assert de == pytest.approx(force @ d, rel=1e-6)
        f1, _ = term.evaluate(u + h * d, False)
        f0, _ = term.evaluate(u - h * d, False)
        fd = (f1 - f0) / (2 * h)
        assert np.linalg.norm(fd - K @ d) <= 1e-6 * np.linalg.norm(K @ d), k
    assert abs(K - K.T).max() <= 1e-12 * abs(K).max()


@pytest.mark.parametrize("quadratic", [False, True])
def test_truss_force_and_tangent_match_central_differences(quadratic):
    region = box_region(3, 3, distort=0.2, seed=1)
    region.lines = {"coil": _helix(1.5, 30, quadratic)}
    basis = _basis(region)
    term = embedded_terms(region, [Reinforcement("coil", 0.01, 1000.0)], basis)
    # strains of ~5-20 %: the geometric term S delta_kl matters
    _check_derivatives(term, basis.N, 0.05)


def test_ring_force_and_tangent_match_central_differences():
    region = box_region(3, 2, analysis="axisymmetric", distort=0.2, seed=2)
    region.mesh = skfem.MeshTri2(region.mesh.doflocs + np.array([[1.0], [0.0]]), region.mesh.t)
    region.points = {"coil": np.array([[1.2, 1.5, 1.77], [0.3, 0.5, 0.9]])}
    basis = _basis(region)
    term = embedded_terms(region, [Reinforcement("coil", 0.02, 500.0)], basis)
    _check_derivatives(term, basis.N, 0.1)


def _expansion(basis, eps: float, dims: int) -> np.ndarray:
    """u = eps (x, y[, 0]) (3D, radial about the z axis) or u_r = eps r (axisymmetric)."""
    X = basis.doflocs
    u = np.zeros(basis.N)
    comp = np.arange(basis.N) % basis.mesh.dim()
    for c in range(dims):
        u[comp == c] = eps * X[c, comp == c]
    return u


@pytest.mark.parametrize("eps", [1e-3, 0.2])
def test_free_ring_energy_and_reaction_closed_form(eps):
    """A ring of radius R expanded by lambda = 1 + eps: Pi = 2 pi R A E eps^2/2 (the wire's
    engineering strain is eps) and the radial reaction dPi/d eps = 2 pi R A E eps."""
    R, A, E = 0.35, 0.01, 2.0e5
    energy = 2 * math.pi * R * A * E * eps * eps / 2
    reaction = 2 * math.pi * R * A * E * eps
    # 3D: a closed ring of 64 quadratic cells around the box's centre line
    region = box_region(3, 3)
    phi = np.linspace(0.0, 2 * np.pi, 129)[:-1]
    pts = np.vstack([R * np.cos(phi), R * np.sin(phi), np.full(phi.size, 0.5)])
    i = np.arange(0, 128, 2)
    cells = np.stack([i, (i + 2) % 128, i + 1], axis=1)
    region.mesh = skfem.MeshTet2(region.mesh.doflocs - np.array([[0.5], [0.5], [0.0]]),
                                 region.mesh.t)
    region.lines = {"ring": (pts, cells)}
    basis = _basis(region)
    term = embedded_terms(region, [Reinforcement("ring", A, E)], basis)
    u = _expansion(basis, eps, 2)
    du = _expansion(basis, 1.0, 2)
    force, _ = term.evaluate(u, False)
    assert term.energy(u) == pytest.approx(energy, rel=1e-6)  # quadratic arcs: ~1e-7
    assert force @ du == pytest.approx(reaction, rel=1e-6)
    # axisymmetric: one ring point
    ax = box_region(2, 2, analysis="axisymmetric")
    ax.points = {"ring": np.array([[R], [0.4]])}
    basis = _basis(ax)
    term = embedded_terms(ax, [Reinforcement("ring", A, E)], basis)
    u = _expansion(basis, eps, 1)
    force, _ = term.evaluate(u, False)
    assert term.energy(u) == pytest.approx(energy, rel=1e-12)
    assert force @ _expansion(basis, 1.0, 1) == pytest.approx(reaction, rel=1e-12)


def test_locate_faces_vertices_and_curved_walls():
    region = box_region(2, 3)
    basis = _basis(region)
    # exactly on shared faces, edges and vertices of the tensor mesh, and inside
    pts = np.array([[0.5, 0.5, 0.5], [0.25, 0.5, 0.5], [0.5, 0.25, 0.75], [0.3, 0.2, 0.1],
                    [1.0, 1.0, 1.0]]).T
    where = locate(basis, pts)
    assert np.all(where.outside_mm == 0.0)
    dofs = basis.element_dofs.reshape(10, 3, -1).transpose(2, 0, 1)
    nodes = basis.doflocs[:, dofs[..., 0]].transpose(1, 2, 0)[where.element]
    phi = np.stack([np.asarray(basis.elem.elem.lbasis(where.xi.T, a)[0]) for a in range(10)], 1)
    assert np.allclose(np.einsum("pa,pad->dp", phi, nodes), pts, atol=1e-12)
    # slightly outside a straight-faceted model of a curved wall: placed, extrapolated
    out = np.array([[1.0 + 0.05, 0.5, 0.5]]).T
    where = locate(basis, out)
    assert 0.05 - 1e-12 <= where.outside_mm[0] < 0.1
    nodes = basis.doflocs[:, dofs[..., 0]].transpose(1, 2, 0)[where.element]
    phi = np.stack([np.asarray(basis.elem.elem.lbasis(where.xi.T, a)[0]) for a in range(10)], 1)
    assert np.allclose(np.einsum("pa,pad->dp", phi, nodes), out, atol=1e-12)
    far = np.array([[1.0 + 0.6 * OUTSIDE_TOLERANCE * 2, 0.5, 0.5]]).T
    with pytest.raises(ValueError, match="outside the host mesh"):
        locate(basis, far, "reinforcements[0].group = 'coil'")


def test_bad_reinforcements_name_the_field():
    region = box_region(2, 3)
    basis = _basis(region)
    with pytest.raises(ValueError, match=r"reinforcements\[0\]\.group = 'coil'.*line group"):
        embedded_terms(region, [Reinforcement("coil", 1.0, 1.0)], basis)
    region.lines = {"coil": _helix(1.0, 10, False)}
    with pytest.raises(ValueError, match=r"reinforcements\[0\]\.area_mm2 = -1"):
        embedded_terms(region, [Reinforcement("coil", -1, 1.0)], basis)


# -- reinforced thick tube vs the closed form ------------------------------------------------


def lame_ring_tube(a: float, b: float, rc: float, E: float, nu: float, p: float,
                   k: float) -> float:
    """Inner radial displacement (mm) of a plane-strain linear elastic tube a < r < b under
    internal pressure p with a smeared hoop reinforcement of radial stiffness k (MPa/mm,
    k = E_w A / (r_c^2 s) for rings of area A every s mm) at r_c: Lame's u = C1 r + C2 / r
    in each layer, u continuous at r_c, sigma_rr(r_c+) - sigma_rr(r_c-) = k u(r_c)."""
    lam = E * nu / ((1 + nu) * (1 - 2 * nu))
    mu = E / (2 * (1 + nu))

    def s(r):
        return [2 * (lam + mu), -2 * mu / r**2]

    def u(r):
        return [r, 1 / r]

    M = np.array([[*s(a), 0, 0], [0, 0, *s(b)], [*u(rc), *(-v for v in u(rc))],
                  [*(-v for v in s(rc)), *s(rc)]], dtype=float)
    M[3, :2] -= k * np.array(u(rc))
    c1, c2, _, _ = np.linalg.solve(M, [-p, 0.0, 0.0, 0.0])
    return c1 * a + c2 / a


def test_lame_ring_closed_form_limits():
    a, b, E, nu, p = 5.0, 10.0, 1.0, 0.3, 1e-3
    lam, mu = E * nu / ((1 + nu) * (1 - 2 * nu)), E / (2 * (1 + nu))
    # plain Lame (k = 0): u(a) = p a^2 / (b^2 - a^2) ((1 - 2 nu) a + b^2 / a) / (2 mu)
    plain = p * a * a / (b * b - a * a) * ((1 - 2 * nu) * a + b * b / a) / (2 * mu)
    assert lame_ring_tube(a, b, 7.5, E, nu, p, 0.0) == pytest.approx(plain, rel=1e-12)
    # a rigid ring at the outer surface: the tube a < r < b with u(b) = 0
    c2 = p / (2 * (lam + mu) / b**2 + 2 * mu / a**2)
    rigid = -c2 / b**2 * a + c2 / a
    assert lame_ring_tube(a, b, b - 1e-9, E, nu, p, 1e12) == pytest.approx(rigid, rel=1e-6)


def _axisym_tube(a, b, s, nr, nz, rc, area, modulus):
    lin = skfem.MeshTri.init_tensor(np.linspace(a, b, nr + 1), np.linspace(0.0, s, nz + 1))
    mesh = skfem.MeshTri2.from_mesh(lin)
    bd = {"inner": tag_facets(mesh, lambda x: np.abs(x[0] - a) < 1e-9),
          "z0": tag_facets(mesh, lambda x: np.abs(x[1]) < 1e-9),
          "z1": tag_facets(mesh, lambda x: np.abs(x[1] - s) < 1e-9)}
    region = Region(mesh, bd, {}, "axisymmetric", points={"coil": np.array([[rc], [s / 2]])})
    return region, [Fixed("z0", (1,)), Fixed("z1", (1,))], [Reinforcement("coil", area, modulus)]


def _tube_3d(a, b, s, nr, nt, rc, area, modulus, cells):
    lin = skfem.MeshTet.init_tensor(np.linspace(a, b, nr + 1), np.linspace(0, np.pi / 2, nt + 1),
                                    np.linspace(0.0, s, 2))
    mesh = skfem.MeshTet2.from_mesh(lin)
    rho, th, z = mesh.doflocs
    tol = 1e-9
    bd = {"inner": tag_facets(mesh, lambda x: np.abs(x[0] - a) < tol),
          "y0": tag_facets(mesh, lambda x: np.abs(x[1]) < tol),
          "x0": tag_facets(mesh, lambda x: np.abs(x[1] - np.pi / 2) < tol),
          "z0": tag_facets(mesh, lambda x: np.abs(x[2]) < tol),
          "z1": tag_facets(mesh, lambda x: np.abs(x[2] - s) < tol)}
    mapped = skfem.MeshTet2(np.vstack([rho * np.cos(th), rho * np.sin(th), z]), mesh.t)
    assert np.array_equal(mapped.facets, mesh.facets)
    phi = np.linspace(0, np.pi / 2, 2 * cells + 1)
    pts = np.vstack([rc * np.cos(phi), rc * np.sin(phi), np.full(phi.size, s / 2)])
    i = np.arange(0, 2 * cells, 2)
    region = Region(mapped, bd, {}, "3d",
                    lines={"coil": (pts, np.stack([i, i + 2, i + 1], axis=1))})
    fixed = [Fixed("z0", (2,)), Fixed("z1", (2,)), Fixed("x0", (0,)), Fixed("y0", (1,))]
    return region, fixed, [Reinforcement("coil", area, modulus)]


def _inner_displacement(sol, a: float) -> float:
    """Mean radial displacement of the inner wall's nodes (structured mesh: uniform)."""
    u, X = sol.steps[-1].u, sol.basis_u.doflocs
    d = sol.basis_u.mesh.dim()
    comp = np.arange(X.shape[1]) % d
    r = np.hypot(X[0], X[1]) if d == 3 else X[0]
    ix = np.flatnonzero((np.abs(r - a) < 1e-7) & (comp == 0))
    ur = u[ix] * X[0, ix] / a + (u[ix + 1] * X[1, ix + 1] / a if d == 3 else 0.0)
    return float(ur.mean())


@pytest.mark.parametrize("analysis", ["axisymmetric", "3d"])
def test_reinforced_tube_matches_composite_lame_closed_form(analysis):
    """Rings of E A = 5.5 s N every s mm at r_c = 7.5 in a 5..10 mm tube (E = 1, nu = 0.3):
    the ring roughly halves the tube's compliance (k b / E ~ 1). The discrete rings converge
    to the smeared closed form like the ring spacing s (a line load's local field); the added
    stiffness is checked, the quantity the ring alone sets."""
    a, b, rc, E, nu, p = 5.0, 10.0, 7.5, 1.0, 0.3, 1e-4
    free = lame_ring_tube(a, b, rc, E, nu, p, 0.0)
    errors = []
    spacings = (0.5, 0.25) if analysis == "axisymmetric" else (1.0,)
    for s in spacings:
        EA = 5.5 * s
        if analysis == "axisymmetric":
            region, fixed, rf = _axisym_tube(a, b, s, round(5 / s), 1, rc, 1.0, EA)
        else:
            region, fixed, rf = _tube_3d(a, b, s, 10, 8, rc, 1.0, EA, 8)
        problem = Problem(region, {"*": LinearElasticMaterial(E, nu)}, fixed,
                          [Pressure("inner", p)], reinforcements=rf)
        sol = solve(problem, Job(steps=1))
        assert sol.converged, sol.message
        ua = _inner_displacement(sol, a)
        ref = lame_ring_tube(a, b, rc, E, nu, p, EA / (rc * rc * s))
        assert ref < 0.65 * free  # the ring matters
        added = (1 / ua - 1 / free) / (1 / ref - 1 / free)
        errors.append(abs(added - 1))
    if analysis == "axisymmetric":
        assert errors[-1] < 0.005
        assert errors[-1] < 0.6 * errors[0]  # first order in the ring spacing
    else:
        assert errors[0] < 0.02


def test_steel_ring_does_not_slow_newton_in_3d():
    """A steel wire (E = 200 GPa, d = 1 mm) in an incompressible silicone tube (Dragon Skin 10
    Medium) at a finite inflation: Newton needs at most 1.5x the iterations of the silicone
    alone at the same load steps (a meshed steel wire stalled Newton, DESIGN.md), and the ring
    holds the wall at r_c (its hoop strain stays below 1e-3 while the tube inflates)."""
    from fea.materials.library import get_material

    a, b, rc, s = 5.0, 10.0, 7.5, 2.0
    silicone = get_material("dragon-skin-10-medium")
    counts, strains = [], []
    for coil in (False, True):
        region, fixed, rf = _tube_3d(a, b, s, 6, 6, rc, math.pi / 4, 2.0e5, 8)
        problem = Problem(region, {"*": silicone}, fixed, [Pressure("inner", 0.02)],
                          reinforcements=rf if coil else [])
        sol = solve(problem, Job(steps=2))
        assert sol.converged, sol.message
        counts.append(sol.newton_iterations_total)
        strains.append(_inner_displacement(sol, a) / a)
        if coil:
            term = embedded_terms(region, rf, sol.basis_u)
            assert np.abs(term.strain(sol.steps[-1].u)).max() < 1e-3
    assert strains[0] > 0.05 and strains[1] < 0.5 * strains[0]
    assert counts[1] <= 1.5 * counts[0], counts


def test_mixed_wire_tangent_matches_central_differences():
    """The mixed form (wire stress as unknown, as fea.system assembles it): its residual is
    the gradient of sum w (sigma (lambda - 1) - sigma^2 / 2E), its tangent the Hessian, and at
    sigma = E (lambda - 1) its force equals the condensed (Biot) wire's."""
    region = box_region(3, 3, distort=0.2, seed=3)
    region.lines = {"coil": _helix(1.25, 20, True)}
    basis = _basis(region)
    term = embedded_terms(region, [Reinforcement("coil", 0.01, 1000.0)], basis)
    rng = np.random.default_rng(4)
    n_u, n_s = basis.N, term.n_stress
    u = 0.05 * rng.standard_normal(n_u)
    sigma = 50.0 * rng.standard_normal(n_s)
    _, _, blocks = term.mixed(u, sigma, True)
    # assemble the (u, sigma) matrix
    sdofs = n_u + np.arange(n_s).reshape(term.weight.shape)  # (c, q)
    rows_u = term.dofs  # (c, A, dim)
    parts = [(rows_u, rows_u), (rows_u, sdofs), (sdofs, rows_u), (sdofs, sdofs)]
    data, ri, ci = [], [], []
    for (r, c), v in zip(parts, blocks, strict=True):
        nc = v.shape[0]
        rr = np.broadcast_to(r.reshape(nc, -1)[:, :, None], (nc, r[0].size, c[0].size))
        cc = np.broadcast_to(c.reshape(nc, -1)[:, None, :], (nc, r[0].size, c[0].size))
        data.append(v.reshape(nc, r[0].size, c[0].size).ravel())
        ri.append(rr.ravel())
        ci.append(cc.ravel())
    n = n_u + n_s
    K = sp.coo_matrix((np.concatenate(data), (np.concatenate(ri), np.concatenate(ci))),
                      shape=(n, n)).tocsr()
    assert abs(K - K.T).max() <= 1e-12 * abs(K).max()
    z = np.concatenate([u, sigma])
    h = 1e-6
    for _ in range(3):
        d = rng.standard_normal(n)
        p1 = term.mixed((z + h * d)[:n_u], (z + h * d)[n_u:], False)
        p0 = term.mixed((z - h * d)[:n_u], (z - h * d)[n_u:], False)
        fd = (np.concatenate(p1[:2]) - np.concatenate(p0[:2])) / (2 * h)
        assert np.linalg.norm(fd - K @ d) <= 1e-6 * np.linalg.norm(K @ d)
    lam = term.strain(u) + 1.0
    r_u, _, _ = term.mixed(u, (term.modulus * (lam - 1.0)).ravel(), False)
    force, _ = term.evaluate(u, False)
    assert np.allclose(r_u, force, rtol=1e-12, atol=1e-12 * np.abs(force).max())
