"""The eliminated rigid-body tangent against central finite differences of the residual, at a
finite rotation (3D, plane strain, axisymmetric).

The body's rotation unknown is psi = l * phi (``fea.rigid``); the tangent it assembles is the
Hessian in exponential coordinates about the current pose: R(delta) = exp([delta]x) R. The
reference is the derivative of the exact gradient in those coordinates, J_l(delta)^T times
the spatial residual (sum r_i, sum b_i x r_i) at the perturbed pose, by central differences
along a path built with ``exp``/``log`` (independent of the solver's own update), with the
assembled psi tangent mapped back by S = J_l(phi) / l.
"""

import numpy as np
import pytest

from fea.materials import YeohMaterial
from fea.problem import Fixed, Pressure, Problem
from fea.rigid import RigidSystem
from fea.rigid_body import RigidBody
from fea.rotation import exp_map, left_jacobian, log_map
from tests.fea._core_meshes import box_region

YEOH = YeohMaterial(0.011, 0.0002, 1.0e-5)


def _body_scaling(system: RigidSystem, x: np.ndarray) -> np.ndarray:
    """S = d(spatial increment)/d(psi) on the active dofs of the (single) body at x."""
    (b,) = system.bodies
    _, phi = system.body_pose(b, x)
    S = np.eye(6)
    S[3:, 3:] = left_jacobian(phi) / b.length
    act = list(b.active)
    return S[np.ix_(act, act)]


def _perturbed(system: RigidSystem, x: np.ndarray, v: np.ndarray, w: np.ndarray, h: float
               ) -> np.ndarray:
    """x moved by h (v on the free dofs; w = (dc, delta) spatially on the body)."""
    (b,) = system.bodies
    out = x + h * v
    c, phi = system.body_pose(b, x)
    full_w = np.zeros(6)
    full_w[list(b.active)] = w
    c = c + h * full_w[:3]
    phi = log_map(exp_map(h * full_w[3:]) @ exp_map(phi))
    full = np.concatenate([c, b.length * phi])
    out[b.offset : b.offset + len(b.active)] = full[list(b.active)]
    return out


def _exact_gradient(system: RigidSystem, x: np.ndarray, t: float, w: np.ndarray, h: float
                    ) -> np.ndarray:
    """The residual at x (perturbed by h along w) in exponential coordinates about x's pose."""
    (b,) = system.bodies
    r = system.evaluate(x.copy(), t, False).residual.copy()
    sl = slice(b.offset, b.offset + len(b.active))
    spatial = np.linalg.solve(_body_scaling(system, x).T, r[sl])
    full_w = np.zeros(6)
    full_w[list(b.active)] = w
    J = np.eye(6)
    J[3:, 3:] = left_jacobian(h * full_w[3:])
    act = list(b.active)
    r[sl] = J[np.ix_(act, act)].T @ spatial
    return r


def _fd_error(system: RigidSystem, x: np.ndarray, t: float = 0.8, seed: int = 3) -> float:
    rng = np.random.default_rng(seed)
    (b,) = system.bodies
    ev = system.evaluate(x, t, True)
    assert ev.min_det_f > 0
    S = _body_scaling(system, x)
    K = system.matrix(ev.data).toarray()
    sl = slice(b.offset, b.offset + len(b.active))
    T = np.eye(system.n)
    T[sl, sl] = np.linalg.inv(S)  # spatial -> psi increments
    K_spatial = T.T @ K @ T  # rows: S^-T (psi rows); columns: psi = S^-1 delta
    keep = system.free | (np.arange(system.n) == -1)
    keep[sl] = True
    worst = 0.0
    for _ in range(3):
        v = np.zeros(system.n)
        v[keep] = rng.standard_normal(keep.sum()) * 0.1
        w = rng.standard_normal(len(b.active))
        v[sl] = 0.0
        d = v.copy()
        d[sl] = w
        h = 1e-6
        fd = (_exact_gradient(system, _perturbed(system, x, v, w, h), t, w, h)
              - _exact_gradient(system, _perturbed(system, x, v, w, -h), t, w, -h)) / (2 * h)
        kv = K_spatial @ d
        worst = max(worst, np.linalg.norm((kv - fd)[keep]) / np.linalg.norm(kv[keep]))
    return worst


def _random_state(system: RigidSystem, phi: np.ndarray, c: np.ndarray, seed: int = 1
                  ) -> np.ndarray:
    rng = np.random.default_rng(seed)
    (b,) = system.bodies
    x = np.zeros(system.n)
    x[: system.inner.n_u] = 0.03 * rng.standard_normal(system.inner.n_u)
    x[system.n_u :] = 1e-3 * rng.standard_normal(system.n - system.n_u)
    full = np.concatenate([c, b.length * phi])
    x[b.offset : b.offset + len(b.active)] = full[list(b.active)]
    x[system.dirichlet.dofs] = 0.0
    system.evaluate(x, 0.8, False)  # places the tied dofs
    return x


@pytest.mark.parametrize("material", [YEOH, YeohMaterial(0.011, 0.0002, 1e-5, 0.5)])
def test_3d_rigid_tangent_at_a_finite_rotation(material):
    region = box_region(2)
    body = RigidBody("top", ("z1",), (0.5, 0.5, 1.0), "free", force_n=(0.001, -0.002, 0.003),
                     moment_nmm=(0.0005, 0.001, -0.0007))
    problem = Problem(region, {"*": material}, [Fixed("z0", (0, 1, 2))],
                      [Pressure("x0", 0.004)], rigid_bodies=[body])
    system = RigidSystem(problem)
    # a 0.3 rad rotation: the mesh near the face stays uninverted with the random field
    phi = 0.3 * np.array([1.0, 2.0, 3.0]) / np.sqrt(14.0)
    x = _random_state(system, phi, np.array([0.05, -0.03, 0.1]))
    err = _fd_error(system, x)
    assert err < 1e-8, err


def test_3d_geometric_term_matters():
    """Without the second-derivative term the check fails: the test can see it."""
    region = box_region(2)
    body = RigidBody("top", ("z1",), (0.5, 0.5, 1.0), "free")
    problem = Problem(region, {"*": YEOH}, [Fixed("z0", (0, 1, 2))],
                      [Pressure("x0", 0.004)], rigid_bodies=[body])
    system = RigidSystem(problem)
    x = _random_state(system, np.array([0.2, -0.1, 0.25]), np.array([0.0, 0.02, 0.05]))
    original = system._geometric
    system._geometric = lambda *args: 0.0 * original(*args)
    assert _fd_error(system, x) > 1e-4


def test_plane_strain_rigid_tangent_at_a_finite_rotation():
    region = box_region(3, dim=2, analysis="plane_strain")
    body = RigidBody("top", ("y1",), (0.5, 1.0, 0.0), "free", force_n=(0.001, 0.002, 0.0),
                     moment_nmm=(0.0, 0.0, 0.001))
    problem = Problem(region, {"*": YEOH}, [Fixed("y0", (0, 1))], [Pressure("x0", 0.004)],
                      rigid_bodies=[body])
    system = RigidSystem(problem)
    x = _random_state(system, np.array([0.0, 0.0, 0.25]), np.array([0.04, 0.06, 0.0]))
    assert _fd_error(system, x) < 1e-8


@pytest.mark.parametrize("sliding", [False, True])
def test_axisymmetric_rigid_tangent(sliding):
    region = box_region(3, dim=2, analysis="axisymmetric")
    mesh = region.mesh
    region.mesh = type(mesh)(mesh.doflocs + np.array([[1.0], [0.0]]), mesh.t)  # r in [1, 2]
    body = RigidBody("cap", ("y1",), (0.0, 1.0, 0.0), "free", force_n=(0.0, 0.01, 0.0),
                     sliding=sliding)
    problem = Problem(region, {"*": YEOH}, [Fixed("y0", (1,))], [Pressure("x0", 0.004)],
                      rigid_bodies=[body])
    system = RigidSystem(problem)
    x = _random_state(system, np.zeros(3), np.array([0.0, 0.07, 0.0]))
    assert _fd_error(system, x) < 1e-8


def test_axisymmetric_rigid_tangent_with_an_embedded_ring():
    """A rigid cap beside an embedded steel ring (its stress unknowns come after p): the
    eliminated tangent still matches the finite differences."""
    from fea.embedded import Reinforcement

    region = box_region(3, dim=2, analysis="axisymmetric")
    mesh = region.mesh
    region.mesh = type(mesh)(mesh.doflocs + np.array([[1.0], [0.0]]), mesh.t)  # r in [1, 2]
    region.points = {"ring": np.array([[1.5, 1.5], [0.5, 0.8]])}
    body = RigidBody("cap", ("y1",), (0.0, 1.0, 0.0), "free", force_n=(0.0, 0.01, 0.0))
    problem = Problem(region, {"*": YEOH}, [Fixed("y0", (1,))], [Pressure("x0", 0.004)],
                      reinforcements=[Reinforcement("ring", 0.01, 2.0e3)], rigid_bodies=[body])
    system = RigidSystem(problem)
    assert system.n_w > 0 and system.w0 == system.inner.w0 + system.n_q
    x = _random_state(system, np.zeros(3), np.array([0.0, 0.07, 0.0]))
    x[system.w0 : system.w0 + system.n_w] = 0.0
    assert _fd_error(system, x) < 1e-8
