"""Every call of the verification catalogue into ``fea``, in one module.

The checks never touch ``fea`` themselves: they call the small functions here, which return
plain numbers in internal units (mm, N, MPa), so a change of the solver's API is a change of
this file. The shipped examples' meshes come from ``geometry.verification`` through
``validation.fea_run.build_region`` (``fea`` imports nothing of ours).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from functools import cache
from typing import Any

import numpy as np

from fea import closed_form
from fea.constitution import yeoh_isochoric
from fea.job import Job
from fea.materials import YeohMaterial
from fea.materials import homogeneous as hom
from fea.materials.fitting import fit_yeoh
from fea.materials.library import available_materials, library_entry, source_data_path
from fea.materials.stability import check_stability
from fea.materials.testdata import read_test_data
from fea.problem import Fixed, Pressure, Problem, Region, VolumeControl
from fea.solve import solve
from fea.system import System
from validation.fea_run import build_region

#: The verification shell and material of the shipped examples (fea/examples/*.toml).
INNER_MM, OUTER_MM = 5.0, 10.0
C10, C20 = 0.011, 0.0002

MODES = tuple(hom.MODES)


def yeoh(c10: float = C10, c20: float = C20, c30: float = 0.0,
         bulk_mpa: float | None = None) -> YeohMaterial:
    """A Yeoh material (incompressible unless ``bulk_mpa``)."""
    return YeohMaterial(c10, c20, c30, bulk_modulus_mpa=bulk_mpa)


# --- closed forms and homogeneous states (independent of the FE solver) -------------------

def closed_form_stretch(shape: str, pressure_mpa: float, inner_mm: float = INNER_MM,
                        outer_mm: float = OUTER_MM) -> float:
    """Inner stretch a/A of the incompressible Yeoh shell (``"cylinder"``/``"sphere"``)."""
    return float(closed_form.inner_stretch(shape, pressure_mpa,
                                           closed_form.YeohCoefficients(C10, C20),
                                           inner_mm, outer_mm))


def closed_form_pressure(shape: str, stretch: float, inner_mm: float = INNER_MM,
                         outer_mm: float = OUTER_MM) -> float:
    """Inner pressure (MPa) that inflates the shell to inner stretch ``stretch``."""
    return float(closed_form.inner_pressure(shape, stretch,
                                            closed_form.YeohCoefficients(C10, C20),
                                            inner_mm, outer_mm))


def homogeneous_nominal_stress(mode: str, stretch: float, c10: float = C10, c20: float = C20,
                               c30: float = 0.0) -> float:
    """Closed-form nominal stress (MPa) of the incompressible Yeoh solid in ``mode``."""
    return float(hom.nominal_stress(mode, stretch, c10, c20, c30))


# --- meshes ------------------------------------------------------------------------------

def _tag_by_vertices(mesh: Any, predicate: Callable[[np.ndarray], np.ndarray]) -> np.ndarray:
    """Boundary facets whose vertices all satisfy ``predicate`` (robust on curved facets)."""
    facets = mesh.boundary_facets()
    ok = np.ones(facets.size, dtype=bool)
    for row in mesh.facets[:, facets]:
        ok &= predicate(mesh.p[:, row])
    return facets[ok]


def quarter_ring(nr: int, nt: int, analysis: str) -> Region:
    """Mapped quarter annulus INNER_MM..OUTER_MM of P2 triangles with curved mid-edge nodes.

    plane strain: boundaries inner, outer, x0, y0; axisymmetric (a hemispherical shell,
    x = r, y = z): inner, outer, axis, z0.
    """
    import skfem

    lin = skfem.MeshTri.init_tensor(np.linspace(INNER_MM, OUTER_MM, nr + 1),
                                    np.linspace(0.0, 0.5 * math.pi, nt + 1))
    polar = skfem.MeshTri2.from_mesh(lin)
    tol = 1e-9
    tags = {
        "inner": _tag_by_vertices(polar, lambda x: np.abs(x[0] - INNER_MM) < tol),
        "outer": _tag_by_vertices(polar, lambda x: np.abs(x[0] - OUTER_MM) < tol),
        "start": _tag_by_vertices(polar, lambda x: np.abs(x[1]) < tol),
        "end": _tag_by_vertices(polar, lambda x: np.abs(x[1] - 0.5 * math.pi) < tol),
    }
    rho, t = polar.doflocs
    if analysis == "plane_strain":
        xy, names = np.vstack([rho * np.cos(t), rho * np.sin(t)]), {"start": "y0", "end": "x0"}
    else:
        xy, names = np.vstack([rho * np.sin(t), rho * np.cos(t)]), {"start": "axis", "end": "z0"}
    mesh = skfem.MeshTri2(xy, polar.t)  # same topology: the facet tags stay valid
    return Region(mesh, {names.get(k, k): v for k, v in tags.items()}, {}, analysis)


def unit_box(n: int, dim: int = 3) -> Region:
    """Unit square/cube of P2 elements with faces x0, x1, y0, y1 (, z0, z1)."""
    import skfem

    axes = [np.linspace(0.0, 1.0, n + 1)] * dim
    lin = skfem.MeshTet.init_tensor(*axes) if dim == 3 else skfem.MeshTri.init_tensor(*axes)
    mesh = (skfem.MeshTet2 if dim == 3 else skfem.MeshTri2).from_mesh(lin)
    faces = {}
    for i, a in enumerate("xyz"[:dim]):
        faces[f"{a}0"] = _tag_by_vertices(mesh, lambda x, i=i: np.abs(x[i]) < 1e-9)
        faces[f"{a}1"] = _tag_by_vertices(mesh, lambda x, i=i: np.abs(x[i] - 1.0) < 1e-9)
    return Region(mesh, faces, {}, "3d" if dim == 3 else "plane_strain")


# --- inflation runs ----------------------------------------------------------------------

@dataclass(frozen=True)
class Inflation:
    """Converged steps of an inflated shell: pressure (MPa), inner stretch a/A, and more."""

    pressures_mpa: tuple[float, ...]
    stretches: tuple[float, ...]
    converged: bool
    message: str
    elements: int
    dofs: int
    reactions: dict[str, tuple[float, ...]]  # last step, per support: force components (N)


def _stretch_of_volume(analysis: str, volume: float) -> float:
    # Cavity of a quarter ring (area), hemisphere (axisymmetric) or octant (3D).
    if analysis == "plane_strain":
        return math.sqrt(4.0 * volume / math.pi) / INNER_MM
    if analysis == "axisymmetric":
        return (3.0 * volume / (2.0 * math.pi)) ** (1 / 3) / INNER_MM
    return (6.0 * volume / math.pi) ** (1 / 3) / INNER_MM


def _solve(region: Region, material: YeohMaterial, constraints: list, loads: list,
           steps: int) -> Any:
    """The one place a solve is set up and run (the solver's API is being reshaped)."""
    problem = Problem(region, {"*": material}, constraints, loads)
    return solve(problem, Job(steps=steps))


def _inflate(region: Region, supports: list[Fixed], pressure_mpa: float, steps: int
             ) -> Inflation:
    sol = _solve(region, yeoh(), supports, [Pressure("inner", pressure_mpa)], steps)
    last = sol.steps[-1] if sol.steps else None
    return Inflation(
        tuple(s.pressures_mpa["inner"] for s in sol.steps),
        tuple(_stretch_of_volume(region.analysis, s.cavity_volumes_mm3["inner"])
              for s in sol.steps),
        sol.converged, sol.message, int(region.mesh.t.shape[1]), int(sol.dofs),
        {k: tuple(float(x) for x in np.ravel(v)) for k, v in (last.reactions.items()
                                                               if last else [])},
    )


@dataclass(frozen=True)
class CappedTube:
    """A closed-end tube with a free rigid cap loaded by the closed form's p pi a^2."""

    axial_stretch_fe: float
    axial_stretch_exact: float
    inner_stretch_fe: float
    inner_stretch_exact: float
    cap_residual_force_n: float
    cap_force_n: float
    converged: bool
    message: str


@cache
def capped_tube(pressure_mpa: float = 0.01, nr: int = 6, nz: int = 2,
                cap_load_scale: float = 1.0) -> CappedTube:
    """Axisymmetric thick tube INNER_MM..OUTER_MM, L = 10 mm, on a roller at z = 0, its end
    tied to a free, radially sliding rigid cap carrying Rivlin's end load p pi a^2
    (``fea.closed_form_tube``); the FE stretches against Rivlin's closed-end solution (the
    inner one from the cavity volume, a = sqrt(V / (pi lambda_z L))). ``cap_load_scale``
    scales the cap load (1 except in tests of the check)."""
    import skfem

    from fea.closed_form import YeohCoefficients
    from fea.closed_form_tube import closed_tube
    from fea.pressure import enclosed_volume
    from fea.rigid_body import RigidBody

    length = 10.0
    lin = skfem.MeshTri.init_tensor(np.linspace(INNER_MM, OUTER_MM, nr + 1),
                                    np.linspace(0.0, length, nz + 1))
    mesh = skfem.MeshTri2.from_mesh(lin)
    tags = {
        "inner": _tag_by_vertices(mesh, lambda x: np.abs(x[0] - INNER_MM) < 1e-9),
        "bottom": _tag_by_vertices(mesh, lambda x: np.abs(x[1]) < 1e-9),
        "top": _tag_by_vertices(mesh, lambda x: np.abs(x[1] - length) < 1e-9),
    }
    region = Region(mesh, tags, {}, "axisymmetric")
    ref = closed_tube(pressure_mpa, YeohCoefficients(C10, C20, 0.0), INNER_MM, OUTER_MM)
    cap = RigidBody("cap", ("top",), (0.0, length, 0.0), "free",
                    force_n=(0.0, cap_load_scale * ref.axial_force_n, 0.0), sliding=True)
    problem = Problem(region, {"*": yeoh()}, [Fixed("bottom", (1,))],
                      [Pressure("inner", pressure_mpa)], rigid_bodies=[cap])
    sol = solve(problem, Job(steps=4))
    nan = float("nan")
    if not sol.steps:
        return CappedTube(nan, ref.axial_stretch, nan, ref.inner_stretch, nan,
                          ref.axial_force_n, False, sol.message)
    last = sol.steps[-1]
    state = last.extra["rigid_bodies"]["cap"]
    lam_z = 1.0 + state.translation_mm[1] / length
    volume = enclosed_volume(region, "inner", last.u, sol.basis_u)
    return CappedTube(lam_z, ref.axial_stretch,
                      math.sqrt(volume / (math.pi * lam_z * length)) / INNER_MM,
                      ref.inner_stretch, float(state.force_n[1]), ref.axial_force_n,
                      sol.converged, sol.message)


@cache
def cylinder_inflation(size_mm: float, pressure_mpa: float, steps: int = 4,
                       layout: str = "mapped") -> Inflation:
    """Plane-strain quarter ring (the shipped example's mesh builder) inflated to ``p``."""
    region = build_region("thick_cylinder", layout=layout, inner_radius_mm=INNER_MM,
                          outer_radius_mm=OUTER_MM, size_mm=size_mm, order=2)
    return _inflate(region, [Fixed("x0", (0,)), Fixed("y0", (1,))], pressure_mpa, steps)


@cache
def sphere_inflation(size_mm: float, pressure_mpa: float, steps: int = 4) -> Inflation:
    """3D octant shell (gmsh tetra10, the shipped example's builder) inflated to ``p``."""
    region = build_region("thick_sphere", inner_radius_mm=INNER_MM, outer_radius_mm=OUTER_MM,
                          size_mm=size_mm, order=2)
    return _inflate(region, [Fixed("x0", (0,)), Fixed("y0", (1,)), Fixed("z0", (2,))],
                    pressure_mpa, steps)


@cache
def axisymmetric_sphere_inflation(nr: int, nt: int, pressure_mpa: float, steps: int = 4
                                  ) -> Inflation:
    """Axisymmetric hemispherical shell (mapped P2 ring) inflated to ``p``."""
    region = quarter_ring(nr, nt, "axisymmetric")
    return _inflate(region, [Fixed("axis", (0,)), Fixed("z0", (1,))], pressure_mpa, steps)


# --- homogeneous blocks ------------------------------------------------------------------

@dataclass(frozen=True)
class BlockState:
    """FE nominal stress on the stretched face (MPa) and the spread of the pressure field."""

    nominal_stress_mpa: float
    pressure_min_mpa: float
    pressure_max_mpa: float
    converged: bool


@cache
def block_state(mode: str, stretch: float, n: int = 2, steps: int = 3) -> BlockState:
    """A unit cube (faces x0/y0/z0 on rollers) stretched homogeneously in ``mode``."""
    region = unit_box(n, 3)
    cons = [Fixed("x0", (0,)), Fixed("y0", (1,)), Fixed("z0", (2,)),
            Fixed("x1", (0,), stretch - 1.0)]
    if mode == "equibiaxial":
        cons.append(Fixed("y1", (1,), stretch - 1.0))
    elif mode == "pure_shear":
        cons.append(Fixed("y1", (1,)))
    sol = _solve(region, yeoh(C10, C20, 3e-6), cons, [], steps)
    last = sol.steps[-1]
    p = np.asarray(last.p) if last.p is not None else np.zeros(1)
    return BlockState(float(last.reactions["x1"][0]), float(p.min()), float(p.max()),
                      sol.converged)


# --- tangents against finite differences -------------------------------------------------

def material_stress_fd_error(seed: int = 3, h: float = 1e-6) -> float:
    """max |P - dW/dF (central FD)| / max |P| at random deformation gradients (Yeoh)."""
    rng = np.random.default_rng(seed)
    F = np.eye(3) + 0.3 * rng.standard_normal((4, 3, 3))
    c = (C10, C20, 3e-5)
    _, P, _ = yeoh_isochoric(F, *c, tangent=False)
    fd = np.zeros_like(P)
    for k in range(3):
        for m in range(3):
            dF = np.zeros((3, 3))
            dF[k, m] = h
            fd[:, k, m] = (yeoh_isochoric(F + dF, *c, tangent=False)[0]
                           - yeoh_isochoric(F - dF, *c, tangent=False)[0]) / (2 * h)
    return float(np.abs(P - fd).max() / np.abs(P).max())


def material_tangent_fd_error(seed: int = 4, h: float = 1e-6) -> float:
    """max |A - dP/dF (central FD)| / max |A| at random deformation gradients (Yeoh)."""
    rng = np.random.default_rng(seed)
    F = np.eye(3) + 0.3 * rng.standard_normal((4, 3, 3))
    c = (C10, C20, 3e-5)
    _, _, tangent = yeoh_isochoric(F, *c, tangent=True)
    A = tangent.full()
    fd = np.zeros_like(A)
    for k in range(3):
        for m in range(3):
            dF = np.zeros((3, 3))
            dF[k, m] = h
            fd[:, :, :, k, m] = (yeoh_isochoric(F + dF, *c, tangent=False)[1]
                                 - yeoh_isochoric(F - dF, *c, tangent=False)[1]) / (2 * h)
    return float(np.abs(A - fd).max() / np.abs(A).max())


def _assembled_fd_error(problem: Problem, amplitude: float, seed: int = 1) -> float:
    """max over 2 random directions of ||K v - FD(v)|| / ||K v|| at a random state."""
    system = System(problem)
    rng = np.random.default_rng(seed)
    x = np.zeros(system.n)
    x[: system.n_u] = amplitude * rng.standard_normal(system.n_u)
    x[system.n_u:] = 1e-3 * rng.standard_normal(system.n - system.n_u)
    t = 0.7
    ev = system.evaluate(x, t, True)
    if not ev.min_det_f > 0:
        raise RuntimeError("the random state inverted an element; lower the amplitude")
    every = np.arange(system.n)
    K = system.pattern.block(every, every).matrix(ev.data)
    worst, h = 0.0, 1e-6
    for _ in range(2):
        v = rng.standard_normal(system.n)
        fd = (system.evaluate(x + h * v, t, False).residual
              - system.evaluate(x - h * v, t, False).residual) / (2 * h)
        kv = K @ v
        worst = max(worst, float(np.linalg.norm(kv - fd) / np.linalg.norm(kv)))
    return worst


def follower_pressure_tangent_fd_error(analysis: str, bulk_mpa: float | None = None) -> float:
    """Assembled tangent with follower cavity pressure vs FD of the residual (2D or 3D)."""
    if analysis == "3d":
        region = unit_box(1, 3)
        mesh = region.mesh
        # shifted to x in [1, 2] so the pressed face x0 is away from the origin
        region.mesh = type(mesh)(mesh.doflocs + np.array([[1.0], [0.0], [0.0]]), mesh.t)
        problem = Problem(region, {"*": yeoh(C10, C20, 1e-5, bulk_mpa)}, [Fixed("y0", (1,))],
                          [Pressure("x0", 0.004), Pressure("z1", -0.002)])
        return _assembled_fd_error(problem, 0.03)
    region = quarter_ring(2, 3, analysis)
    sym, comp = ("x0", 0) if analysis == "plane_strain" else ("z0", 1)
    problem = Problem(region, {"*": yeoh(C10, C20, 1e-5, bulk_mpa)}, [Fixed(sym, (comp,))],
                      [Pressure("inner", 0.01)])
    return _assembled_fd_error(problem, 0.3)


def volume_control_tangent_fd_error(analysis: str = "plane_strain") -> float:
    """Assembled tangent with the cavity volume prescribed (pressure unknown) vs FD."""
    region = quarter_ring(2, 3, analysis)
    problem = Problem(region, {"*": yeoh(C10, C20, 1e-5)}, [],
                      volume_control=VolumeControl("inner", 100.0))
    return _assembled_fd_error(problem, 0.3)


# --- the material library ----------------------------------------------------------------

@dataclass(frozen=True)
class CurveFit:
    """A library material refitted to its shipped curve, with the data for independent checks."""

    name: str
    library: tuple[float, float, float]
    refit: tuple[float, float, float]
    r2: float
    order: int
    modes: tuple[str, ...]
    strain_max: float
    data: dict[str, tuple[np.ndarray, np.ndarray]]  # mode -> (stretch, nominal stress MPa)


def shipped_curves() -> tuple[str, ...]:
    """Library materials fitted to a shipped tensile curve (Yeoh entries with data)."""
    return tuple(n for n in available_materials() if "source_file" in library_entry(n))


@cache
def refit_shipped_curve(name: str) -> CurveFit:
    """Refit ``name``'s shipped curve with the library's own settings (order, modes, range)."""
    entry = library_entry(name)
    settings = entry["fit"]
    data = read_test_data(source_data_path(name))
    fit = fit_yeoh(data, settings["strain_max"], settings["order"], tuple(settings["modes"]))
    curves = {}
    for mode in settings["modes"]:
        curve = data.curve(mode)
        stretch, stress = np.asarray(curve.stretch), np.asarray(curve.nominal_stress_mpa)
        keep = (stretch - 1.0 > 0.0) & (stretch - 1.0 <= settings["strain_max"])
        curves[mode] = (stretch[keep], stress[keep])
    return CurveFit(name, (entry["c10_mpa"], entry["c20_mpa"], entry["c30_mpa"]),
                    fit.coefficients, fit.r2, settings["order"], tuple(settings["modes"]),
                    settings["strain_max"], curves)


def drucker_stable(coefficients: tuple[float, float, float], stretch_min: float = 1 / 3,
                   stretch_max: float = 3.0) -> bool:
    """fea's Drucker stability verdict for the three homogeneous modes on the range."""
    return bool(check_stability(*coefficients, stretch_min=stretch_min,
                                stretch_max=stretch_max).stable)


# --- an independent FE code ----------------------------------------------------------------

def felupe_cylinder_stretch(n_radial: int = 3, n_theta: int = 6) -> tuple[float, float] | None:
    """(inner stretch, pressure MPa) of FElupe's plane-strain quarter ring (quad9, u/p/J) at
    the benchmark's pressure, or None when FElupe is not installed (the ``bench`` extra)."""
    from fea import benchmark

    if benchmark.felupe_available() is not None:
        return None
    result = benchmark.felupe_cylinder(n_radial, n_theta)
    return float(result["inner_stretch"]), benchmark.CYLINDER_PRESSURE_KPA / 1000.0
