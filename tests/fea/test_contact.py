"""Frictionless penalty self-contact (``fea.contact``) against finite differences and the
closed form of two stacked blocks in uniaxial compression."""

import numpy as np
import pytest
import skfem
from scipy.optimize import brentq

from fea.contact import Contact, ContactTerms, gap_and_gradient, p2_shape, pressure_law
from fea.job import Job
from fea.materials import YeohMaterial
from fea.problem import Fixed, Problem, Region
from fea.solve import solve
from tests.fea._core_meshes import tag_facets

MATERIAL = YeohMaterial(0.011, 0.0002, 0.0)  # incompressible (mixed u/p)
GAP = 0.1  # mm between the blocks


def _two_blocks(n: int = 2, gap: float = GAP) -> Region:
    """Unit cubes z in [0, 1] and [1 + gap, 2 + gap]: one mesh, two bodies. Boundaries: the
    lower's bottom ``z0``, the upper's top ``z1``, the symmetry planes ``x0``, ``y0``; the
    facing faces are in no group (the exterior)."""
    axes = [np.linspace(0.0, 1.0, n + 1)] * 3
    lo = skfem.MeshTet.init_tensor(*axes)
    hi = skfem.MeshTet.init_tensor(axes[0], axes[1], axes[2] + 1.0 + gap)
    p = np.hstack([lo.p, hi.p])
    t = np.hstack([lo.t, hi.t + lo.p.shape[1]])
    mesh = skfem.MeshTet2.from_mesh(skfem.MeshTet(p, t))
    top = 2.0 + gap
    boundaries = {
        "z0": tag_facets(mesh, lambda x: np.abs(x[2]) < 1e-9),
        "z1": tag_facets(mesh, lambda x: np.abs(x[2] - top) < 1e-9),
        "x0": tag_facets(mesh, lambda x: np.abs(x[0]) < 1e-9),
        "y0": tag_facets(mesh, lambda x: np.abs(x[1]) < 1e-9),
    }
    return Region(mesh, boundaries, {}, "3d")


def test_the_gap_gradient_matches_finite_differences():
    """A curved P2 master facet (perturbed nodes) and a slave off its plane."""
    rng = np.random.default_rng(3)
    flat = np.array([[0.3, 0.3, 0.05], [0, 0, 0], [1, 0, 0], [0, 1, 0],
                     [0.5, 0, 0], [0.5, 0.5, 0], [0, 0.5, 0]], float)
    x = flat[None] + 0.05 * rng.standard_normal((5, 7, 3))
    xi = rng.uniform(0.1, 0.4, (5, 2))
    _g, dg = gap_and_gradient(x, xi)
    h = 1e-6
    for j in range(7):
        for k in range(3):
            e = np.zeros_like(x)
            e[:, j, k] = h
            fd = (gap_and_gradient(x + e, xi)[0] - gap_and_gradient(x - e, xi)[0]) / (2 * h)
            np.testing.assert_allclose(dg[:, j, k], fd, rtol=1e-7, atol=1e-9)


def test_the_p2_shape_functions_interpolate_and_differentiate():
    xi = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [0.5, 0.0], [0.5, 0.5], [0.0, 0.5]])
    N, _dN = p2_shape(xi)
    np.testing.assert_allclose(N, np.eye(6), atol=1e-15)  # nodal at a, b, c, ab, bc, ca
    pts = np.array([[0.2, 0.3], [0.6, 0.1]])
    h = 1e-7
    for k in range(2):
        e = np.zeros(2)
        e[k] = h
        fd = (p2_shape(pts + e)[0] - p2_shape(pts - e)[0]) / (2 * h)
        np.testing.assert_allclose(p2_shape(pts)[1][:, :, k], fd, atol=1e-8)


def _terms(region, k=5.0, softening=0.0):
    basis = skfem.CellBasis(region.mesh, skfem.ElementVector(skfem.ElementTetP2()), intorder=2)
    return ContactTerms(region, [Contact(None, 0.5, k, softening)], basis, 0.022), basis


def test_the_facing_faces_pair_every_midside_node_at_the_reference_gap():
    region = _two_blocks(n=2)
    terms, _basis = _terms(region)
    # a 2 x 2 face split into 8 triangles has 16 edges: both faces are slaves of the other
    assert terms.n_pairs == 32
    np.testing.assert_allclose(terms.gap0, GAP, atol=1e-12)
    assert terms.xi.min() >= 0.0 and terms.xi.sum(axis=1).max() <= 1.0 + 1e-12
    # half of each face's area (1 mm^2) on each side: the two passes carry k * area once
    np.testing.assert_allclose(terms.stiffness.sum(), 5.0 * 1.0, rtol=1e-12)


@pytest.mark.parametrize("softening", [0.0, 0.05])
def test_the_tangent_matches_finite_differences_of_the_residual(softening):
    region = _two_blocks(n=2)
    terms, basis = _terms(region, softening=softening)
    rng = np.random.default_rng(0)
    x = basis.doflocs
    u = np.zeros(basis.N)
    upper = x[2] > 1.0 + GAP / 2
    u[2::3] = np.where(upper[2::3], -1.5 * GAP, 0.0)  # the upper block 0.05 mm into the lower
    u += 0.01 * rng.standard_normal(basis.N)  # and a rough, rotated contact surface
    _r, (active, K), state = terms.evaluate(u, True)
    assert state["active_pairs"] >= 10 and active.size == state["active_pairs"]
    # dense tangent from the active pairs' blocks (the others add nothing)
    Kd = np.zeros((basis.N, basis.N))
    d = terms.dofs
    for i, block in zip(active, K, strict=True):
        Kd[np.ix_(d[i], d[i])] += block
    h = 1e-7
    for j in np.unique(d)[::7]:
        e = np.zeros(basis.N)
        e[j] = h
        fd = (terms.evaluate(u + e, False)[0] - terms.evaluate(u - e, False)[0]) / (2 * h)
        np.testing.assert_allclose(Kd[:, j], fd, rtol=1e-5, atol=1e-6 * np.abs(Kd).max())


def _uniaxial_nominal_stress(lam: float, m: YeohMaterial) -> float:
    """Incompressible uniaxial Yeoh: P = 2 (lam - lam^-2) dW/dI1 (MPa)."""
    i1 = lam**2 + 2.0 / lam
    dw = m.c10_mpa + 2.0 * m.c20_mpa * (i1 - 3.0) + 3.0 * m.c30_mpa * (i1 - 3.0) ** 2
    return 2.0 * (lam - lam**-2) * dw


@pytest.mark.parametrize("softening", [0.0, 0.004])
def test_stacked_blocks_in_contact_match_the_uniaxial_closed_form(softening):
    """The upper block's top is pushed down by d > gap; symmetry planes and a sliding base
    keep both blocks homogeneous. Equilibrium: both at the stretch lam with
    d = gap + 2 (1 - lam) - g and -P(lam) = k p(g) over the 1 mm^2 face (the penalty law,
    ``pressure_law``; with softening 0.004 mm the 0.0015 mm overlap lies in its soft part)."""
    k, d = 5.0, 0.3
    region = _two_blocks(n=2)
    constraints = [Fixed("z0", (2,)), Fixed("x0", (0,)), Fixed("y0", (1,)),
                   Fixed("z1", (2,), -d)]
    problem = Problem(region, {"*": MATERIAL}, constraints,
                      contacts=[Contact(None, 0.5, k, softening)])
    sol = solve(problem, Job(steps=6))
    assert sol.converged, sol.message
    last = sol.steps[-1]

    def gap(lam):  # the gap at which the contact pressure balances P(lam)
        return brentq(lambda g: -k * pressure_law(np.array([g]), softening)[0][0]
                      + _uniaxial_nominal_stress(lam, MATERIAL), -1.0, softening or 1e-12)

    lam = brentq(lambda s: GAP + 2 * (1 - s) - gap(s) - d, 0.5, 0.99)
    force = -_uniaxial_nominal_stress(lam, MATERIAL)  # compressive: P < 0
    state = last.extra["contact"]
    assert state["normal_force_n"] == pytest.approx(force, rel=1e-6)
    assert state["max_penetration_mm"] == pytest.approx(max(0.0, -gap(lam)), rel=1e-5)
    # the lower block's top has moved down by 1 - lam
    x = sol.basis_u.doflocs
    top_lo = np.flatnonzero((np.abs(x[2] - 1.0) < 1e-9) & (np.arange(x.shape[1]) % 3 == 2))
    np.testing.assert_allclose(last.u[top_lo], -(1.0 - lam), rtol=1e-6)
    # the base carries the same force (its support pushes up, +z)
    assert last.reactions["z0"][2] == pytest.approx(force, rel=1e-6)


def test_the_contact_blocks_land_alike_in_the_solver_layout():
    """Without prescribed motion the tangent is assembled straight into the solver's upper
    triangle (``System.reduce_output``); with pairs in contact that matrix equals the upper
    triangle of the full tangent."""
    import scipy.sparse as sp

    from fea.system import System

    region = _two_blocks(n=2)
    problem = Problem(region, {"*": MATERIAL}, [Fixed("z0", (0, 1, 2))],
                      contacts=[Contact(None, 0.5, 5.0, 0.01)])
    system = System(problem)
    x = np.zeros(system.n)
    loc = system.basis_u.doflocs
    x[2 : system.n_u : 3] = np.where(loc[2, 2::3] > 1.0 + GAP / 2, -1.5 * GAP, 0.0)
    full = system.evaluate(x, 1.0, True)
    assert full.contact["active_pairs"] >= 10
    ff = system.pattern.block(system.free_map, system.free_map, upper=True)
    want = sp.triu(ff.matrix(full.data))
    system.reduce_output(ff.target(), ff.select.size)
    reduced = system.evaluate(x, 1.0, True)
    ff.direct = True
    got = ff.matrix(reduced.data)
    assert abs(got - want).max() <= 1e-12 * abs(want).max()


def test_the_softened_law_is_c1_and_its_derivative_is_exact():
    s = 0.01
    g = np.linspace(-0.03, 0.03, 601)
    de, d2e = pressure_law(g, s)
    np.testing.assert_allclose(de[g <= -s], g[g <= -s])  # the hard law beyond -s
    assert np.all(de[g >= s] == 0.0) and np.all(de <= 0.0)
    h = 1e-7
    fd = (pressure_law(g + h, s)[0] - pressure_law(g - h, s)[0]) / (2 * h)
    # also across the joins at -s and s (d2e has a kink there: O(h / s) in the difference)
    np.testing.assert_allclose(d2e, fd, atol=1e-5)


def test_a_surface_without_facing_pairs_adds_nothing():
    """One cube's exterior faces nothing within the search gap: no pairs, and the solve is
    the plain one (the pattern takes an empty contact block)."""
    from tests.fea._core_meshes import box_region

    region = box_region(2)
    constraints = [Fixed("z0", (0, 1, 2)), Fixed("z1", (2,), -0.1)]
    plain = solve(Problem(region, {"*": MATERIAL}, constraints), Job(steps=1))
    contact = solve(Problem(region, {"*": MATERIAL}, constraints,
                            contacts=[Contact(None, 0.2)]), Job(steps=1))
    assert plain.converged and contact.converged, contact.message
    assert contact.steps[-1].extra["contact"]["pairs"] == 0
    np.testing.assert_allclose(contact.steps[-1].u, plain.steps[-1].u, atol=1e-12)


def test_no_contact_before_the_gap_closes():
    region = _two_blocks(n=1)
    problem = Problem(region, {"*": MATERIAL},
                      [Fixed("z0", (2,)), Fixed("x0", (0,)), Fixed("y0", (1,)),
                       Fixed("z1", (2,), -0.5 * GAP)], contacts=[Contact(None, 0.5, 5.0)])
    sol = solve(problem, Job(steps=1))
    assert sol.converged, sol.message
    assert sol.steps[-1].extra["contact"]["active_pairs"] == 0
    assert np.abs(sol.steps[-1].reactions["z0"]).max() < 1e-12


@pytest.mark.parametrize("contact, message", [
    (Contact("nope"), "contacts[0].boundary = 'nope' is not allowed"),
    (Contact(None, 0.0), "contacts[0].search_gap_mm = 0.0 is not allowed"),
    (Contact(None, 1.0, -2.0), "contacts[0].penalty_n_per_mm3 = -2.0 is not allowed"),
    (Contact(None, 1.0, None, 1.0), "contacts[0].softening_mm = 1.0 is not allowed"),
])
def test_bad_contacts_are_rejected_naming_the_field(contact, message):
    problem = Problem(_two_blocks(n=1), {"*": MATERIAL}, [Fixed("z0", (0, 1, 2))],
                      contacts=[contact])
    with pytest.raises(ValueError) as err:
        solve(problem)
    assert message in str(err.value)


def test_a_pattern_names_the_union_of_its_boundaries():
    from fea.contact import surface_facets, surface_names

    b = {"cavity_E1_L1": np.array([3, 1]), "cavity_E2_L1": np.array([2]), "top": np.array([9])}
    assert surface_names(b, "cavity_*") == ["cavity_E1_L1", "cavity_E2_L1"]
    assert surface_names(b, "top") == ["top"]
    assert surface_names(b, "nope*") == [] and surface_names(b, "nope") == []
    assert surface_facets(None, b, "cavity_*").tolist() == [1, 2, 3]


def test_the_case_table_names_its_bad_key():
    from pydantic import ValidationError

    from fea.case_contact import ContactSpec

    assert ContactSpec(boundary="cavity_*").to_core() == Contact("cavity_*", 2.0, None, 0.0)
    assert ContactSpec(boundary="exterior").to_core().boundary is None
    with pytest.raises(ValidationError, match="search_gap_mm"):
        ContactSpec(boundary="cavity_*", search_gap_mm=0.0)
    with pytest.raises(ValidationError, match="boundary"):
        ContactSpec()
