"""The assembled tangent (incl. follower pressure and volume control) against central finite
differences of the assembled residual, in 3D, plane strain and axisymmetry."""

import numpy as np
import pytest

from fea.linear_solver import is_symmetric
from fea.materials import LinearElasticMaterial, YeohMaterial
from fea.problem import Fixed, Pressure, Problem, Region, VolumeControl
from fea.system import System
from tests.fea._core_meshes import box_region, ring_region

YEOH = YeohMaterial(0.011, 0.0002, 1.0e-5)


def _fd_error(system: System, seed: int = 1, amplitude: float = 0.03) -> float:
    """max over 2 random directions of ||K v - FD(v)|| / ||K v|| at a random state."""
    rng = np.random.default_rng(seed)
    x = np.zeros(system.n)
    x[: system.n_u] = amplitude * rng.standard_normal(system.n_u)
    x[system.n_u :] = 1e-3 * rng.standard_normal(system.n - system.n_u)
    t = 0.7
    ev = system.evaluate(x, t, True)
    assert ev.min_det_f > 0
    every = np.arange(system.n)
    K = system.pattern.block(every, every).matrix(ev.data)
    worst = 0.0
    for _ in range(2):
        v = rng.standard_normal(system.n)
        h = 1e-6
        fd = (system.evaluate(x + h * v, t, False).residual
              - system.evaluate(x - h * v, t, False).residual) / (2 * h)
        kv = K @ v
        worst = max(worst, np.linalg.norm(kv - fd) / np.linalg.norm(kv))
    return worst


def _shifted_box(n: int = 1) -> Region:
    """Box [1, 2] x [0, 1] x [0, 1]: its face x = 1 encloses a positive volume with the origin."""
    region = box_region(n)
    mesh = region.mesh
    region.mesh = type(mesh)(mesh.doflocs + np.array([[1.0], [0.0], [0.0]]), mesh.t)
    return region


@pytest.mark.parametrize("material", [YEOH, YeohMaterial(0.011, 0.0002, 1e-5, 0.5)])
def test_3d_tangent_with_open_follower_pressure(material):
    region = _shifted_box()
    problem = Problem(region, {"*": material}, [Fixed("y0", (1,))],
                      [Pressure("x0", 0.004), Pressure("z1", -0.002)])
    system = System(problem)
    assert system.mixed == material.incompressible
    assert _fd_error(system) < 1e-6


def test_3d_tangent_with_volume_control_and_two_materials():
    region = _shifted_box(2)
    region.subdomains = {"coil": np.arange(6)}
    problem = Problem(
        region, {"*": YEOH, "coil": LinearElasticMaterial(1.0, 0.3)}, [Fixed("x1", (0, 1, 2))],
        volume_control=VolumeControl("x0", 0.5),
    )
    system = System(problem)
    assert system.n == system.n_u + system.n_p + 1
    assert _fd_error(system) < 1e-6


@pytest.mark.parametrize("analysis", ["plane_strain", "axisymmetric"])
@pytest.mark.parametrize("bulk", [None, 0.3])
def test_2d_tangent_with_follower_pressure(analysis, bulk):
    region = ring_region(5.0, 10.0, 2, 3, analysis)
    material = YeohMaterial(0.011, 0.0002, 1e-5, bulk)
    sym = "x0" if analysis == "plane_strain" else "z0"
    comp = 0 if analysis == "plane_strain" else 1
    problem = Problem(region, {"*": material}, [Fixed(sym, (comp,))], [Pressure("inner", 0.01)])
    assert _fd_error(System(problem), amplitude=0.3) < 1e-6


@pytest.mark.parametrize("analysis", ["plane_strain", "axisymmetric"])
def test_2d_tangent_with_volume_control(analysis):
    region = ring_region(5.0, 10.0, 2, 3, analysis)
    problem = Problem(region, {"*": YEOH}, [], volume_control=VolumeControl("inner", 100.0))
    assert _fd_error(System(problem), amplitude=0.3) < 1e-6


def test_closed_cavity_pressure_tangent_is_symmetric_open_one_is_not():
    """Conservative load (cavity closed by the symmetry lines) -> symmetric reduced tangent."""
    rng = np.random.default_rng(3)
    region = ring_region(5.0, 10.0, 2, 4, "plane_strain")
    closed = Problem(region, {"*": YEOH}, [Fixed("x0", (0,)), Fixed("y0", (1,))],
                     [Pressure("inner", 0.01)])
    # the same load on a face whose edges move freely: not conservative
    opened = Problem(region, {"*": YEOH}, [Fixed("x0", (0,))], [Pressure("outer", 0.01)])
    results = []
    for problem in (closed, opened):
        s = System(problem)
        x = np.zeros(s.n)
        x[: s.n_u] = 0.05 * rng.standard_normal(s.n_u)
        x[s.dirichlet.dofs] = 0.0
        ev = s.evaluate(x, 1.0, True)
        results.append(is_symmetric(s.pattern.block(s.free_map, s.free_map).matrix(ev.data)))
    assert results == [True, False]



def test_parallel_chunked_assembly_equals_single_chunk(monkeypatch):
    import fea.system as fs

    region = _shifted_box(2)
    problem = Problem(region, {"*": YEOH}, [Fixed("y0", (1,))], [Pressure("x0", 0.004)])
    single = System(problem)
    monkeypatch.setattr(fs, "PARALLEL_MIN_ELEMENTS", 1)
    monkeypatch.setattr(fs, "WORKERS", 3)
    chunked = System(problem)
    assert len(single.chunks) == 1 and len(chunked.chunks) == 3
    x = np.zeros(single.n)
    x[: single.n_u] = 0.02 * np.random.default_rng(4).standard_normal(single.n_u)
    a, b = single.evaluate(x, 0.5, True), chunked.evaluate(x, 0.5, True)
    assert np.allclose(a.residual, b.residual, rtol=0, atol=1e-14 * np.abs(a.residual).max())
    assert np.allclose(a.data, b.data, rtol=0, atol=1e-13 * np.abs(a.data).max())
