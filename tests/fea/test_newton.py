"""Newton-Raphson, load stepping, failure handling, constraints, reactions and solvers."""

import itertools

import numpy as np
import pytest
import skfem

from fea import Fixed, Job, Pressure, Problem, Region, Rotation, VolumeControl, solve
from fea.constraints import rotation_matrix
from fea.linear_solver import pardiso_available
from fea.materials import YeohMaterial
from fea.newton import NewtonSolver
from tests.fea._core_meshes import box_region, ring_region, tag_facets

SOFT = YeohMaterial(0.011, 0.0002)
COMPRESSIBLE = YeohMaterial(0.011, 0.0002, bulk_modulus_mpa=0.1)


def _uniaxial(lam: float, material=SOFT, **job) -> tuple[Problem, Job]:
    cons = [Fixed("x0", (0,)), Fixed("y0", (1,)), Fixed("z0", (2,)),
            Fixed("x1", (0,), lam - 1.0)]
    return Problem(box_region(1), {"*": material}, cons), Job(**job)


@pytest.mark.parametrize(
    ("change", "match"),
    [
        (dict(steps=0), "steps = 0"),
        (dict(tolerance=0.0), "tolerance = 0.0"),
        (dict(max_newton_iterations=0), "max_newton_iterations = 0"),
        (dict(linear_solver="mumps"), "linear_solver = 'mumps'"),
        (dict(det_f_range=(1.5, 2.0)), "det_f_range = \\(1.5, 2.0\\)"),
    ],
)
def test_bad_job_controls_raise_naming_the_field(change, match):
    with pytest.raises(ValueError, match=match):
        Job(**change)


@pytest.mark.parametrize(
    ("change", "match"),
    [
        (dict(formulation="displacement"), "formulation = 'displacement' is not allowed"),
        (dict(constraints=[Fixed("nowhere", (0,))]), "constraints\\[0\\].boundary = 'nowhere'"),
        (dict(constraints=[Fixed("x0", (3,))]), "constraints\\[0\\].components = \\(3,\\)"),
        (dict(loads=[Pressure("top", 0.01)]), "loads\\[0\\].boundary = 'top'"),
        (dict(volume_control=VolumeControl("x7", 1.0)), "volume_control.boundary = 'x7'"),
        (dict(materials={"gel": SOFT}), "materials key 'gel'"),
    ],
)
def test_bad_problem_definitions_raise_before_assembly(change, match):
    problem, _ = _uniaxial(1.2)
    for key, value in change.items():
        setattr(problem, key, value)
    with pytest.raises(ValueError, match=match):
        solve(problem)


def test_rotation_not_allowed_in_axisymmetry():
    region = ring_region(5.0, 10.0, 1, 2, "axisymmetric")
    problem = Problem(region, {"*": SOFT}, [Rotation("z0", (0, 0, 1), (0, 0, 0), 0.1)])
    with pytest.raises(ValueError, match="Rotation is not allowed in an axisymmetric"):
        solve(problem)


def test_quadratic_convergence_and_on_step_callback():
    seen = []
    sol = solve(*_uniaxial(2.0, steps=3), on_step=seen.append)
    assert sol.converged and sol.message == "converged"
    assert [s.load_factor for s in seen] == pytest.approx([1 / 3, 2 / 3, 1.0])
    assert sol.newton_iterations_total == sum(s.newton_iterations for s in sol.steps)
    for step in sol.steps:
        r = step.residual_norms
        assert r[-1] < 1e-8
        for prev, nxt in itertools.pairwise(r):
            if 1e-12 < prev < 0.1:
                assert nxt < 10 * prev**2  # quadratic rate of the consistent tangent


def test_tolerance_is_relative_so_units_do_not_matter():
    """Scaling all moduli and loads by 1e6 gives the same iterations and displacements."""
    region = ring_region(5.0, 10.0, 2, 4, "plane_strain")
    cons = [Fixed("x0", (0,)), Fixed("y0", (1,))]
    sols = []
    for scale in (1.0, 1e6):
        mat = YeohMaterial(0.011 * scale, 0.0002 * scale)
        sols.append(solve(Problem(region, {"*": mat}, cons, [Pressure("inner", 0.008 * scale)]),
                          Job(steps=3)))
    a, b = sols
    assert [s.newton_iterations for s in a.steps] == [s.newton_iterations for s in b.steps]
    assert np.allclose(a.steps[-1].u, b.steps[-1].u, rtol=1e-7, atol=1e-9)
    assert np.allclose(a.steps[-1].p * 1e6, b.steps[-1].p, rtol=1e-6)


def test_inverted_element_is_detected_with_a_clear_message():
    solver = NewtonSolver(*_uniaxial(1.5))
    s = solver.system
    x = np.zeros(s.n)
    x[: s.n_u] = -2.0 * s.basis_u.doflocs[np.arange(s.n_u) % 3, np.arange(s.n_u)]
    out = solver.step(x, 0.1)  # predictor mirrored through the origin: J < 0 everywhere
    assert not out.converged
    assert out.reason.startswith("inverted element: J = ")
    assert "<= 0 in element" in out.reason


def test_failed_solve_keeps_last_converged_steps_and_says_why():
    """Compressing a block beyond zero length cannot converge past load factor ~1/1.2."""
    sol = solve(*_uniaxial(1.0 - 1.2, material=COMPRESSIBLE, steps=4, max_newton_iterations=8))
    assert not sol.converged
    assert sol.message.startswith("max step cuts (8) reached at load factor")
    assert sol.steps and 0.5 <= sol.steps[-1].load_factor < 1 / 1.2
    assert np.isfinite(sol.steps[-1].u).all()
    assert any(why in sol.message for why in ("inverted element", "no convergence", "stalled"))


def test_stall_detection_on_a_plateau_and_not_on_a_slow_start():
    from fea.newton import STALL_FROM, stalled

    # the 37.5 kPa step of robot_one_group: a plateau at ~8e-4
    plateau = [1.4e-1, 2.0e-3, 7.4e-4, 8.2e-4, 8.2e-4, 8.1e-4, 8.0e-4, 8.1e-4]
    assert stalled(plateau)
    assert not stalled(plateau[: STALL_FROM - 1])
    # fae_3d's first step: the residual rises before Newton's quadratic phase
    slow = [0.74, 0.65, 0.71, 0.87, 0.65, 0.34, 0.048, 2e-3, 4e-6]
    assert not any(stalled(slow[:k]) for k in range(1, len(slow) + 1))


def test_adaptive_steps_cut_back_and_still_reach_the_load():
    """Inflation to an inner stretch ~ 2.2 in ONE requested step needs cut-backs."""
    region = ring_region(5.0, 10.0, 2, 4, "plane_strain")
    problem = Problem(region, {"*": SOFT}, [Fixed("x0", (0,)), Fixed("y0", (1,))],
                      [Pressure("inner", 0.016)])
    sol = solve(problem, Job(steps=1, max_newton_iterations=5))
    assert sol.converged, sol.message
    assert len(sol.steps) > 1 and sol.steps[-1].load_factor == 1.0
    la = np.sqrt(4 * sol.steps[-1].cavity_volumes_mm3["inner"] / np.pi) / 5.0
    assert la > 2.0


@pytest.mark.parametrize("dim", [2, 3])
def test_rigid_rotation_is_exact_and_stress_free(dim):
    """Rotating one face (nothing else held) rotates the body rigidly by 60 degrees."""
    angle = np.pi / 3
    region = box_region(1, dim, "3d" if dim == 3 else "plane_strain")
    problem = Problem(region, {"*": SOFT},
                      [Rotation("x0", (0, 0, 1), (0.0, 0.5, 0.0), angle)])
    sol = solve(problem, Job(steps=3))
    assert sol.converged, sol.message
    X = sol.basis_u.doflocs - np.array([0.0, 0.5, 0.0])[:dim, None]
    n = X.shape[1]
    R = rotation_matrix(np.array([0.0, 0.0, 1.0]), angle)[:dim, :dim]
    expected = ((R - np.eye(dim)) @ X)[np.arange(n) % dim, np.arange(n)]
    assert np.abs(sol.steps[-1].u - expected).max() < 1e-9
    assert np.abs(sol.steps[-1].p).max() < 1e-12
    assert np.abs(sol.steps[-1].reactions["x0"]).max() < 1e-12


def test_bending_rotation_reactions_balance():
    """Block fixed at x0, face x1 rotated 15 degrees about y through its centre: the
    reactions of both faces are in force and moment equilibrium (no other loads)."""
    centre = (1.0, 0.5, 0.5)
    problem = Problem(box_region(2), {"*": COMPRESSIBLE},
                      [Fixed("x0", (0, 1, 2)), Rotation("x1", (0, 1, 0), centre, np.radians(15))])
    sol = solve(problem, Job(steps=3))
    assert sol.converged, sol.message
    r0, r1 = sol.steps[-1].reactions["x0"], sol.steps[-1].reactions["x1"]
    scale = np.abs(r1[3:]).max()
    assert scale > 1e-4
    assert np.allclose(r0[:3] + r1[:3], 0.0, atol=1e-9 * scale)
    m1_origin = r1[3:] + np.cross(np.array(centre), r1[:3])
    assert np.allclose(r0[3:] + m1_origin, 0.0, atol=1e-9 * scale)
    assert abs(r1[4]) == pytest.approx(scale)  # the moment is about y


@pytest.mark.skipif(not pardiso_available(), reason="pypardiso not installed")
def test_pardiso_and_superlu_agree():
    region = ring_region(5.0, 10.0, 2, 4, "plane_strain")
    cons = [Fixed("x0", (0,)), Fixed("y0", (1,))]
    sols = {}
    for kind in ("pardiso", "superlu"):
        sols[kind] = solve(Problem(region, {"*": SOFT}, cons, [Pressure("inner", 0.008)]),
                           Job(steps=2, linear_solver=kind))
    assert sols["pardiso"].linear_solver == "pardiso (symmetric indefinite)"
    assert sols["superlu"].linear_solver == "superlu"
    assert np.allclose(sols["pardiso"].steps[-1].u, sols["superlu"].steps[-1].u, atol=1e-9)
    # an open, non-conservative pressure surface selects the unsymmetric mode
    open_problem = Problem(region, {"*": SOFT}, [Fixed("x0", (0,))],
                           [Pressure("outer", -0.002)])
    assert solve(open_problem, Job(steps=2)).linear_solver == "pardiso (unsymmetric)"


def test_bad_region_tags_are_named():
    problem, _ = _uniaxial(1.2)
    mesh = problem.region.mesh
    interior = np.setdiff1d(np.arange(mesh.nfacets), mesh.boundary_facets())[:3]
    problem.region.boundaries["inside"] = interior
    problem.loads = [Pressure("inside", 0.01)]
    with pytest.raises(ValueError, match=r"loads\[0\].boundary = 'inside'.*interior facets"):
        solve(problem)
    problem.region.boundaries["inside"] = np.array([mesh.nfacets + 5])
    with pytest.raises(ValueError, match=r"region\.boundaries\['inside'\]"):
        solve(problem)


def test_auto_falls_back_to_superlu_without_pypardiso(monkeypatch):
    import fea.linear_solver as ls

    monkeypatch.setattr(ls, "pardiso_available", lambda: False)
    assert ls.choose_solver("auto") == "superlu"
    with pytest.raises(ValueError, match="linear_solver = 'pardiso' is not allowed here"):
        ls.choose_solver("pardiso")
    sol = solve(*_uniaxial(1.3, steps=1))
    assert sol.converged and sol.linear_solver == "superlu"


@pytest.mark.skipif(not pardiso_available(), reason="pypardiso not installed")
@pytest.mark.parametrize("where", ["near the clamp", "at the free end"])
def test_stiff_coil_in_silicone(where):
    """Steel (E = 200 GPa) in silicone (mu = 0.022 MPa). (1) Symmetry is tested on the surface
    terms alone: the load stiffness of the open surface (its end on y = 0 is free) is a tiny
    part of the matrix, still detected. (2) At the free end the steel rotates rigidly; the
    linearised rotation stretches it, so full Newton steps raise the residual norm by 1e5:
    the line search's slope test (dx . R halved) still accepts them and the solve converges
    (with the residual-norm test alone it stalled at load factor 0)."""
    from fea.materials import LinearElasticMaterial

    region = ring_region(5.0, 10.0, 2, 4, "plane_strain")
    mesh = region.mesh
    cx = mesh.p[0, mesh.t].mean(axis=0)
    region.subdomains = {"coil": np.flatnonzero(cx < 2.5 if where == "near the clamp"
                                                else cx > 6.5)}
    problem = Problem(region, {"*": SOFT, "coil": LinearElasticMaterial(2.0e5, 0.3)},
                      [Fixed("x0", (0, 1))], [Pressure("outer", -1e-4)])
    sol = solve(problem, Job(steps=1))
    assert sol.converged, sol.message
    assert sol.linear_solver == "pardiso (unsymmetric)"
    # the steel's stress round-off (~ eps E per point, whatever its stress) leaves a force
    # residual of ~1e-8 of this small load; the energy criterion accepts it
    assert sol.steps[-1].residual_norms[-1] < 1e-6


@pytest.mark.parametrize("youngs_mpa", [2.0e5, 2.0e6])
def test_stiff_inclusion_converges_at_round_off_and_matches_rigid_reference(youngs_mpa):
    """Plane-strain bilayer: silicone (mu = 0.022 MPa) on x < 1/2 bonded to a stiff block
    (E / mu ~ 1e7 and 1e8) on x > 1/2, the stiff end pulled by d = 1 um. The stiff block's
    stress round-off (eps E, independent of its tiny stress) keeps the force residual above
    1e-8 of the reactions (the reported FAU-with-coil failure, here: no convergence at load
    factor 0); the energy criterion converges. Independent reference: the silicone half
    alone with the interface moved rigidly (u = (d, 0), a Dirichlet condition); the
    difference is the stiff block's compliance, ~ mu / E."""
    from fea.materials import LinearElasticMaterial

    d, n = 1e-3, 4
    region = box_region(n, 2, "plane_strain")
    mesh = region.mesh
    region.subdomains = {"stiff": np.flatnonzero(mesh.p[0, mesh.t].mean(axis=0) > 0.5)}
    supports = [Fixed("x0", (0,)), Fixed("y0", (1,))]
    sol = solve(Problem(region, {"*": SOFT, "stiff": LinearElasticMaterial(youngs_mpa, 0.3)},
                        [*supports, Fixed("x1", (0,), d)]), Job(steps=2))
    assert sol.converged, sol.message
    if youngs_mpa >= 2.0e6:  # the force criterion alone could not have been met
        assert max(s.residual_norms[-1] for s in sol.steps) > 10 * sol.job.tolerance
    half = skfem.MeshTri2.from_mesh(skfem.MeshTri.init_tensor(
        np.linspace(0.0, 0.5, n // 2 + 1), np.linspace(0.0, 1.0, n + 1)))
    faces = {"x0": tag_facets(half, lambda x: np.abs(x[0]) < 1e-9),
             "y0": tag_facets(half, lambda x: np.abs(x[1]) < 1e-9),
             "x1": tag_facets(half, lambda x: np.abs(x[0] - 0.5) < 1e-9)}
    ref = solve(Problem(Region(half, faces, {}, "plane_strain"), {"*": SOFT},
                        [*supports, Fixed("x1", (0,), d), Fixed("x1", (1,), 0.0)]),
                Job(steps=2))
    assert ref.converged, ref.message
    # the stiff block's compliance: measured 2.3e-6 (reactions) and 5e-6 (displacements,
    # relative to d) at E = 2e5, ten times less at 2e6
    tol = 100.0 * 0.022 / youngs_mpa
    r, r_ref = sol.steps[-1].reactions["x0"], ref.steps[-1].reactions["x0"]
    assert abs(r[0]) > 1e-4
    assert np.abs(r[:2] - r_ref[:2]).max() < tol * abs(r_ref[0])
    # displacements of the silicone nodes, matched by position and component (interleaved)
    key = lambda xy: [(*np.round(v, 9), i % 2) for i, v in enumerate(xy.T)]  # noqa: E731
    index = {k: i for i, k in enumerate(key(sol.basis_u.doflocs))}
    mine = [index[k] for k in key(ref.basis_u.doflocs)]
    assert np.abs(sol.steps[-1].u[mine] - ref.steps[-1].u).max() < tol * d


def test_predictor_reproduces_polynomials_of_its_order():
    """The load-step predictor is the Lagrange polynomial through the converged states: exact
    for a cubic path through four (non-uniform) states, linear through two."""
    from fea.newton import extrapolate

    rng = np.random.default_rng(1)
    coef = rng.standard_normal((4, 5))
    path = lambda t: sum(c * t**k for k, c in enumerate(coef))  # noqa: E731
    ts = [0.0, 0.2, 0.35, 0.6]
    assert np.allclose(extrapolate([(t, path(t)) for t in ts], 0.8), path(0.8), atol=1e-12)
    line = lambda t: coef[0] + coef[1] * t  # noqa: E731
    assert np.allclose(extrapolate([(0.1, line(0.1)), (0.3, line(0.3))], 0.7), line(0.7))
    # from the unloaded state (0 at t = 0) with the initial slope: exact for a quadratic
    quad = lambda t: coef[1] * t + coef[2] * t**2  # noqa: E731
    got = extrapolate([(0.0, quad(0.0)), (0.2, quad(0.2))], 0.5, slope0=coef[1])
    assert np.allclose(got, quad(0.5), atol=1e-12)


def test_tangent_skip_prediction_follows_the_quadratic_rate():
    """r_k+1 = C r_k^2: after 1e-1, 1e-3 (C = 0.1) the next is 1e-7, the one after 1e-15."""
    from fea.newton import predicted_converged

    assert not predicted_converged([1e-1, 1e-3], 1e-8)  # next: 1e-7 > tol / 10
    assert predicted_converged([1e-3, 1e-7], 1e-8)  # next: 1e-15
    assert not predicted_converged([1e-3, 9e-4], 1e-8)  # linear rate: no prediction
    assert not predicted_converged([1e-7], 1e-8)  # one norm: no rate


@pytest.mark.parametrize("material", [SOFT, COMPRESSIBLE])
def test_upper_triangle_assembly_equals_the_full_tangent(material):
    """The symmetric solver's direct assembly (cells' local upper triangles scattered into the
    free-free upper CSR) gives the upper triangle of the fully assembled free-free tangent."""
    from fea.system import System

    cons = [Fixed("x0", (0,)), Fixed("y0", (1,)), Fixed("z0", (2,))]
    problem = Problem(box_region(2, distort=0.1), {"*": material}, cons)
    system = System(problem)
    x = np.zeros(system.n)
    x[: system.n_u] = 0.01 * np.random.default_rng(3).standard_normal(system.n_u)
    x[system.dirichlet.dofs] = 0.0
    if system.mixed:
        x[system.n_u :] = 1e-3
    full = system.evaluate(x, 1.0, True).data
    ff = system.pattern.block(system.free_map, system.free_map, upper=True)
    expected = ff.matrix(full).toarray()
    system.reduce_output(ff.target(), ff.select.size)
    ff.direct = True
    got = ff.matrix(system.evaluate(x, 1.0, True).data).toarray()
    assert np.abs(expected).max() > 0.0
    assert np.allclose(got, expected, rtol=0.0, atol=1e-13 * np.abs(expected).max())
    assert np.allclose(np.tril(got, -1), 0.0)
