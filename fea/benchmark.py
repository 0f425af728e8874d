"""Benchmark of the FEA (issue 5 item 9), run as ``pasoro fea bench [--quick] [--json]``.

It reports through the progress callback ``progress(stage, done, total, info)`` and meshes
through the ``mesher(case) -> Region`` it is given (``fea`` has no mesher of its own: the edge
passes ``validation.fea_run.case_region``). The figures and their history: docs/fea.md.

(a) Plane-strain thick cylinder (A = 5, B = 10 mm, incompressible Yeoh C10 = 0.011,
    C20 = 0.0002 MPa, 9.53 kPa: inner stretch ~1.5) solved by pasoro and by FElupe in the same
    run, each refined until the inner-stretch error against the closed form
    (``fea.closed_form``) is <= 1e-5; reports DOFs, Newton iterations, wall time and the ratio
    pasoro / FElupe. FElupe (optional ``bench`` extra) runs its u/p/J three-field
    ``NearlyIncompressible`` on biquadratic quad9 quarter-ring meshes with
    ``SolidBodyPressure`` on the inner arc, a user Yeoh ``Material`` (its AD backends need
    tensortrax/jax, not installed), bulk modulus K = 1e4 MPa (K/mu = 4.5e5: the compressibility
    error in the stretch is ~1e-7), and PyPardiso as its linear solver where installed (so
    both codes use the same direct solver; FElupe's default is SciPy's spsolve). pasoro runs
    on the mapped polar grid (``mesh.layout = "mapped"``, P2/P1 triangles with all nodes
    mapped from (r, theta), the triangle analogue of FElupe's mapped quad9 ring), refined by
    ``mesh.size_mm``; its unstructured gmsh mesh is timed alongside for comparison (not in
    the ratio). Both codes run 5 equal load steps.
(b) 3D thick sphere octant on tetra10 at about 45k DOFs: seconds per Newton iteration, share
    of linear solve vs assembly + residual, peak memory (``ru_maxrss``), error vs closed form.

Also :func:`convergence_study` / :func:`observed_order` (the tests use them at coarse sizes).
Wall times include meshing and problem setup (gmsh for pasoro, numpy for FElupe), not result
files; each code is warmed up once (imports) before it is timed, and the two picked cylinder
runs are timed 7 times, alternating the codes so both see the same machine load (the 2-core
machine may be shared); the table shows the fastest, the JSON also the medians.
"""

from __future__ import annotations

import math
import os
import resource
import time
from collections.abc import Callable
from typing import Any

import numpy as np

A_MM, B_MM = 5.0, 10.0
C10, C20 = 0.011, 0.0002
CYLINDER_PRESSURE_KPA = 9.53
SPHERE_PRESSURE_KPA = 17.0
TARGET_ERROR = 1e-5
FELUPE_BULK_MPA = 1.0e4


def _case(kind: str, size_mm: float, pressure_kpa: float, steps: int,
          layout: str = "unstructured"):
    from fea.case import parse_case

    return parse_case(
        {
            "geometry": {"kind": kind, "inner_radius_mm": A_MM, "outer_radius_mm": B_MM},
            "mesh": {"size_mm": size_mm, "order": 2, "layout": layout},
            "material": {"model": "yeoh", "c10_mpa": C10, "c20_mpa": C20,
                         "incompressible": True},
            "load": {"cavity_pressure_kpa": pressure_kpa, "steps": steps},
        }
    )


#: ``mesher(case) -> fea.problem.Region``: meshes a built-in case (given by the edge).
Mesher = Callable[[Any], Any]


def pasoro_inflation(kind: str, size_mm: float, pressure_kpa: float, steps: int = 5,
                     layout: str = "unstructured", *, mesher: Mesher) -> dict:
    """Mesh + solve one built-in inflation case; error of the inner stretch vs closed form."""
    from fea.run import run_region

    start = time.perf_counter()
    case = _case(kind, size_mm, pressure_kpa, steps, layout)
    region = mesher(case)
    result = run_region(case, region, None, mesh_s=time.perf_counter() - start)
    wall = time.perf_counter() - start
    err = result["error_vs_closed_form"]
    return {
        "code": "pasoro",
        "size_mm": size_mm,
        "layout": layout,
        "dofs": int(result["dofs"]),
        "newton_iterations": int(result["newton_iterations_total"]),
        "wall_s": wall,
        "solve_s": float(result["solve_s"]),
        "converged": bool(result["converged"]),
        "inner_stretch": err["fe"],
        "error": err["abs_error"],
        "linear_solver": result["linear_solver"],
        "timings": result["timings"],
        "elements": result["elements"],
    }


def exact_stretch(kind: str, pressure_kpa: float) -> float:
    from fea.closed_form import YeohCoefficients, inner_stretch

    shape = {"thick_cylinder": "cylinder", "thick_sphere": "sphere"}[kind]
    return inner_stretch(shape, pressure_kpa / 1000.0, YeohCoefficients(C10, C20), A_MM, B_MM)


def felupe_available() -> str | None:
    """None if FElupe imports, else the reason."""
    try:
        import felupe  # noqa: F401
    except ImportError as exc:
        return f"FElupe is not installed ({exc}); install the 'bench' extra: pip install '.[bench]'"
    return None


def yeoh_stress_tangent(F: np.ndarray, tangent: bool):
    """Isochoric Yeoh P = W1 D and A = W11 D⊗D + W1 J^-2/3 [2 I⊠I - 4/3 (F⊗H + H⊗F)
    + 4/9 I1 H⊗H + 2/3 I1 H⊙H] (D = dI1bar/dF = J^-2/3 (2F - 2/3 I1 H), H = F^-T), in FElupe's
    layout (3, 3, points, cells). Written here, not borrowed from ``fea.constitution``, so the
    peer shares no code with the solver under test."""
    J = np.linalg.det(np.moveaxis(F, (0, 1), (-2, -1)))
    H = np.moveaxis(np.linalg.inv(np.moveaxis(F, (0, 1), (-2, -1))), (-1, -2), (0, 1))
    I1 = np.einsum("iJ...,iJ...->...", F, F)
    jm23 = np.cbrt(J) ** -2
    x = jm23 * I1 - 3.0
    W1 = C10 + 2.0 * C20 * x
    D = jm23 * (2.0 * F - (2.0 / 3.0) * I1 * H)
    P = W1 * D
    if not tangent:
        return P
    eye = np.eye(3)
    ii = np.einsum("ik,JL->iJkL", eye, eye)[..., None, None]
    outer = lambda a, b: np.einsum("iJ...,kL...->iJkL...", a, b)  # noqa: E731
    hxh = np.einsum("iL...,kJ...->iJkL...", H, H)
    d2 = 2.0 * ii - (4.0 / 3.0) * (outer(F, H) + outer(H, F))
    d2 = d2 + (4.0 / 9.0) * I1 * outer(H, H) + (2.0 / 3.0) * I1 * hxh
    return (2.0 * C20) * outer(D, D) + (W1 * jm23) * d2


def _felupe_yeoh():
    """The isochoric Yeoh solid as a user-defined FElupe ``Material``."""
    import felupe as fem

    def stress(x, **_):
        return [yeoh_stress_tangent(x[0], False), x[-1]]

    def elasticity(x, **_):
        return [yeoh_stress_tangent(x[0], True)]

    return fem.Material(stress, elasticity)


def quarter_ring_quad9(n_radial: int, n_theta: int):
    """Biquadratic quad9 mesh of the quarter ring, nodes mapped from (r, theta) onto the arcs."""
    import felupe as fem

    mesh = fem.Rectangle(a=(A_MM, 0.0), b=(B_MM, math.pi / 2), n=(n_radial + 1, n_theta + 1))
    mesh = mesh.add_midpoints_edges().add_midpoints_faces()
    r, t = mesh.points[:, 0].copy(), mesh.points[:, 1].copy()
    points = np.column_stack([r * np.cos(t), r * np.sin(t)])
    points[np.isclose(t, math.pi / 2), 0] = 0.0
    points[np.isclose(t, 0.0), 1] = 0.0
    return fem.Mesh(points, mesh.cells, mesh.cell_type), r, t


def cavity_area_quadratic_arc(points: np.ndarray) -> float:
    """Area enclosed by a chain of quadratic arcs (corner, mid, corner, ...) and the origin.

    A = 1/2 integral (x dy - y dx); the radial symmetry lines add nothing. 3-point Gauss is exact
    (the integrand is a cubic in the edge parameter).
    """
    xi = np.array([-math.sqrt(0.6), 0.0, math.sqrt(0.6)])
    w = np.array([5.0, 8.0, 5.0]) / 9.0
    n = np.stack([0.5 * xi * (xi - 1), 1 - xi**2, 0.5 * xi * (xi + 1)])  # (3 nodes, 3 points)
    dn = np.stack([xi - 0.5, -2 * xi, xi + 0.5])
    area = 0.0
    for k in range(0, len(points) - 2, 2):
        p = points[k : k + 3]
        x, dx = n.T @ p, dn.T @ p
        area += 0.5 * float(np.sum(w * (x[:, 0] * dx[:, 1] - x[:, 1] * dx[:, 0])))
    return area


class mkl_threads:  # noqa: N801 (a context manager used like a function)
    """Run a block with MKL (pardiso) limited to ``n`` threads, then restore the setting.

    pasoro uses one MKL thread below ``fea.linear_solver.SINGLE_THREAD_BELOW`` unknowns; the
    benchmark also times FElupe that way, so the ratio is against FElupe's faster setting.
    """

    def __init__(self, n: int) -> None:
        self.n, self.lib, self.before = n, None, 0

    def __enter__(self) -> mkl_threads:
        try:
            import pypardiso

            self.lib = pypardiso.ps.libmkl
        except (ImportError, AttributeError):
            return self
        self.before = self.lib.MKL_Get_Max_Threads()
        self.lib.MKL_Set_Num_Threads(self.n)
        return self

    def __exit__(self, *exc: object) -> None:
        if self.lib is not None:
            self.lib.MKL_Set_Num_Threads(self.before)


def felupe_cylinder(n_radial: int, n_theta: int, steps: int = 5, threads: int | None = None
                    ) -> dict:
    """FElupe's plane-strain thick cylinder (three-field u/p/J, quad9), timed end to end;
    ``threads``: MKL threads for its pardiso solves (None: MKL's default, all cores)."""
    if threads is not None:
        with mkl_threads(threads):
            result = felupe_cylinder(n_radial, n_theta, steps)
        result["mkl_threads"] = threads
        return result
    import felupe as fem

    start = time.perf_counter()
    mesh, r, t = quarter_ring_quad9(n_radial, n_theta)
    region = fem.RegionBiQuadraticQuad(mesh)
    field = fem.FieldsMixed(region, n=3, planestrain=True)
    boundaries = fem.dof.symmetry(field[0], axes=(True, True))
    umat = fem.NearlyIncompressible(_felupe_yeoh(), bulk=FELUPE_BULK_MPA)
    solid = fem.SolidBody(umat, field)
    inner = np.isclose(r, A_MM)
    region_p = fem.RegionBiQuadraticQuadBoundary(mesh, mask=inner, ensure_3d=True)
    pressure = fem.SolidBodyPressure(fem.FieldContainer([fem.FieldPlaneStrain(region_p, dim=2)]))
    table = fem.math.linsteps([0, 1], num=steps) * CYLINDER_PRESSURE_KPA / 1000.0
    step = fem.Step(items=[solid, pressure], ramp={pressure: table}, boundaries=boundaries)
    iterations: list[int] = []

    def count(context, state):  # a FElupe plugin: called after each converged substep
        iterations.append(int(context.substep.iterations))

    kwargs: dict[str, Any] = {"tol": 1e-8, "verbose": 0}
    solver = "scipy spsolve (SuperLU)"
    try:
        import pypardiso

        kwargs["solver"] = pypardiso.spsolve
        solver = "pypardiso spsolve"
    except ImportError:
        pass
    solve_start = time.perf_counter()
    fem.Job(steps=[step], plugins=[count]).evaluate(**kwargs)
    wall = time.perf_counter() - start
    solve = time.perf_counter() - solve_start
    order = np.argsort(t[inner])
    x = mesh.points[inner][order] + field[0].values[inner][order]
    area = cavity_area_quadratic_arc(x)
    stretch = math.sqrt(4 * area / math.pi) / A_MM
    exact = exact_stretch("thick_cylinder", CYLINDER_PRESSURE_KPA)
    return {
        "code": "felupe",
        "mesh": f"quad9 {n_radial} x {n_theta}",
        "level": [n_radial, n_theta],
        "dofs": int(sum(f.values.size for f in field.fields)),
        "newton_iterations": int(sum(iterations)),
        "wall_s": wall,
        "solve_s": solve,
        "converged": True,
        "inner_stretch": stretch,
        "error": abs(stretch - exact),
        "linear_solver": solver,
    }


def refine_until(run: Callable[[Any], dict], levels: list, target: float,
                 progress: Callable[[str], None]) -> list:
    """Run ``levels`` in order until a run's error is <= target; all runs, last = the pick."""
    runs = []
    for level in levels:
        result = run(level)
        runs.append(result)
        progress(f"{result['code']}: {result['dofs']} dofs, error {result['error']:.2e}, "
                 f"{result['wall_s']:.2f} s")
        if result["error"] <= target:
            break
    return runs


def interleaved_wall_times(
    runs: dict[str, Callable[[], dict]], repeats: int
) -> dict[str, dict[str, float]]:
    """Time each code ``repeats`` times, alternating them, so both see the same machine load.

    Returns per code the minimum and the median wall time (s) and all samples.
    """
    samples: dict[str, list[dict]] = {name: [] for name in runs}
    for _ in range(repeats):
        for name, run in runs.items():
            samples[name].append(run())
    out = {}
    for name, results in samples.items():
        wall = [r["wall_s"] for r in results]
        solve = [r["solve_s"] for r in results]
        out[name] = {"min_s": min(wall), "median_s": float(np.median(wall)), "all_s": wall,
                     "solve_min_s": min(solve), "solve_median_s": float(np.median(solve))}
    return out


def observed_order(h: list[float], errors: list[float]) -> float:
    """Least-squares slope of log(error) against log(h)."""
    slope, _ = np.polyfit(np.log(np.asarray(h)), np.log(np.asarray(errors)), 1)
    return float(slope)


def convergence_study(kind: str, sizes_mm: list[float], pressure_kpa: float,
                      steps: int = 5, *, mesher: Mesher) -> dict:
    """Inner-stretch error at several mesh sizes; h = (measure / elements)^(1/dim) (mm)."""
    dim = 2 if kind == "thick_cylinder" else 3
    measure = (math.pi * (B_MM**2 - A_MM**2) / 4 if dim == 2
               else math.pi * (B_MM**3 - A_MM**3) / 6)
    runs = [pasoro_inflation(kind, s, pressure_kpa, steps, mesher=mesher) for s in sizes_mm]
    h = [(measure / r["elements"]) ** (1.0 / dim) for r in runs]
    errors = [r["error"] for r in runs]
    return {"kind": kind, "size_mm": sizes_mm, "h_mm": h, "dofs": [r["dofs"] for r in runs],
            "error": errors, "order": observed_order(h, errors), "runs": runs}


def sphere_iteration_timing(size_mm: float, steps: int = 5, *, mesher: Mesher) -> dict:
    """3D sphere octant (tetra10): s per Newton iteration and where the time goes."""
    run = pasoro_inflation("thick_sphere", size_mm, SPHERE_PRESSURE_KPA, steps, mesher=mesher)
    t = run["timings"]
    iters = max(run["newton_iterations"], 1)
    work = t.get("assembly_s", 0.0) + t.get("residual_s", 0.0) + t.get("linear_solve_s", 0.0)
    return {
        "dofs": run["dofs"],
        "size_mm": size_mm,
        "newton_iterations": run["newton_iterations"],
        "s_per_iteration": work / iters,
        "wall_s": run["wall_s"],
        "linear_solve_share": t.get("linear_solve_s", 0.0) / work if work else None,
        "assembly_residual_share": (t.get("assembly_s", 0.0) + t.get("residual_s", 0.0)) / work
        if work else None,
        "peak_memory_mib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0,
        "error": run["error"],
        "inner_stretch": run["inner_stretch"],
        "linear_solver": run["linear_solver"],
    }


def format_table(result: dict) -> str:
    """Plain-text table of the benchmark result."""
    target = result["cylinder"]["target_error"]
    lines = [f"(a) plane-strain thick cylinder, 9.53 kPa, target inner-stretch error <= {target:g}"
             + (" (--quick)" if result.get("quick") else ""),
             f"{'code':14} {'DOFs':>7} {'iters':>6} {'wall s':>8} {'error':>9}  solver"]
    for name in ("pasoro", "pasoro_unstructured", "felupe"):
        pick = result["cylinder"].get(name)
        if pick:
            label = {"pasoro": "pasoro mapped", "pasoro_unstructured": "pasoro gmsh"}.get(
                name, name)
            lines.append(f"{label:14} {pick['dofs']:7d} {pick['newton_iterations']:6d} "
                         f"{pick['wall_s']:8.2f} {pick['error']:9.2e}  {pick['linear_solver']}")
    cyl = result["cylinder"]
    ratio = cyl.get("wall_ratio_pasoro_over_felupe")
    if ratio is not None:
        lines.append(f"ratio pasoro/FElupe wall time: {ratio:.3f} (fastest of interleaved "
                     f"runs; medians: {cyl['wall_ratio_median']:.3f}); solve only (no "
                     f"meshing): {cyl['solve_ratio_pasoro_over_felupe']:.3f}; gmsh mesh "
                     f"median ratio {cyl['unstructured_wall_ratio_median']:.3f}; load average "
                     f"{cyl['load_average']}")
    else:
        lines.append(f"FElupe: {result['cylinder'].get('felupe_skipped')}")
    for study in result.get("convergence", {}).values():
        pairs = ", ".join(f"{d} dofs {e:.2e}" for d, e in zip(study["dofs"], study["error"],
                                                               strict=True))
        lines.append(f"convergence {study['kind']}: {pairs}; observed order "
                     f"{study['order']:.2f}")
    s = result["sphere"]
    lines += [
        "(b) thick sphere octant, tetra10, 17 kPa",
        f"DOFs {s['dofs']}, {s['newton_iterations']} Newton iterations, "
        f"{s['s_per_iteration']:.3f} s/iteration, linear solve {100 * s['linear_solve_share']:.0f}"
        f" %, assembly+residual {100 * s['assembly_residual_share']:.0f} %, peak memory "
        f"{s['peak_memory_mib']:.0f} MiB, inner-stretch error {s['error']:.2e}",
    ]
    return "\n".join(lines)


def run_benchmark(mesher: Mesher, quick: bool = False,
                  progress: Callable[..., None] | None = None) -> dict:
    """Both parts; ``quick`` uses small sizes (a smoke run, not the published figures).

    ``progress("bench", done, None, info)`` reports each finished run."""
    done = [0]

    def say(msg: str) -> None:
        done[0] += 1
        if progress is not None:
            progress("bench", done[0], None, msg)

    def inflate(*args: Any, **kwargs: Any) -> dict:
        return pasoro_inflation(*args, mesher=mesher, **kwargs)

    sizes = [1.0, 0.8] if quick else [1.0, 0.8, 0.7, 0.6, 0.5, 0.4]
    # mapped polar grids (n_radial x n_theta): 2 x 5, 3 x 6, 4 x 8, 4 x 10, 5 x 12
    mapped_sizes = [2.5, 2.0] if quick else [2.5, 2.0, 1.6, 1.25, 1.0]
    felupe_levels = [(2, 4), (3, 6)] if quick else [(2, 4), (3, 6), (4, 8), (5, 10), (6, 12),
                                                    (8, 16), (10, 20)]
    target = 1e-3 if quick else TARGET_ERROR
    repeats = 2 if quick else 7
    say("warm-up (imports)")
    inflate("thick_cylinder", 2.0, CYLINDER_PRESSURE_KPA)
    cylinder: dict[str, Any] = {"target_error": target, "pressure_kpa": CYLINDER_PRESSURE_KPA}
    def strip(rs: list[dict]) -> list[dict]:
        return [{k: v for k, v in r.items() if k != "timings"} for r in rs]

    runs = refine_until(
        lambda s: inflate("thick_cylinder", s, CYLINDER_PRESSURE_KPA, layout="mapped"),
        mapped_sizes, target, say,
    )
    cylinder["pasoro_runs"] = strip(runs)
    cylinder["pasoro"] = cylinder["pasoro_runs"][-1]
    # the unstructured gmsh mesh for comparison (not in the ratio)
    cylinder["pasoro_unstructured_runs"] = strip(refine_until(
        lambda s: inflate("thick_cylinder", s, CYLINDER_PRESSURE_KPA), sizes, target,
        say,
    ))
    cylinder["pasoro_unstructured"] = cylinder["pasoro_unstructured_runs"][-1]
    reason = felupe_available()
    if reason is None:
        felupe_cylinder(2, 4)
        fruns = refine_until(lambda nm: felupe_cylinder(*nm), felupe_levels, target, say)
        cylinder["felupe_runs"] = fruns
        cylinder["felupe"] = fruns[-1]
        size, level = cylinder["pasoro"]["size_mm"], fruns[-1]["level"]
        size_u = cylinder["pasoro_unstructured"]["size_mm"]
        say(f"timing the picks interleaved, {repeats} times each")
        times = interleaved_wall_times(
            {"pasoro": lambda: inflate("thick_cylinder", size, CYLINDER_PRESSURE_KPA,
                                                layout="mapped"),
             "pasoro_unstructured": lambda: inflate("thick_cylinder", size_u,
                                                             CYLINDER_PRESSURE_KPA),
             "felupe": lambda: felupe_cylinder(*level),
             "felupe_1_thread": lambda: felupe_cylinder(*level, threads=1)},
            repeats,
        )
        cylinder["wall_times"] = times
        # the peer's faster MKL setting (by median) is the one compared against
        peer = min(("felupe", "felupe_1_thread"), key=lambda k: times[k]["median_s"])
        cylinder["felupe_setting"] = ("MKL default threads" if peer == "felupe"
                                      else "MKL 1 thread")
        for name in ("pasoro", "pasoro_unstructured", "felupe"):
            cylinder[name]["wall_s"] = times[name if name != "felupe" else peer]["min_s"]
            cylinder[name]["wall_median_s"] = times[name if name != "felupe" else peer][
                "median_s"]
        cylinder["felupe"]["linear_solver"] += f" ({cylinder['felupe_setting']})"
        cylinder["wall_ratio_pasoro_over_felupe"] = (
            times["pasoro"]["min_s"] / times[peer]["min_s"]
        )
        cylinder["wall_ratio_median"] = times["pasoro"]["median_s"] / times[peer]["median_s"]
        cylinder["solve_ratio_pasoro_over_felupe"] = (
            times["pasoro"]["solve_min_s"] / times[peer]["solve_min_s"]
        )
        cylinder["unstructured_wall_ratio_median"] = (
            times["pasoro_unstructured"]["median_s"] / times[peer]["median_s"])
        cylinder["load_average"] = list(os.getloadavg()) if hasattr(os, "getloadavg") else None
        cylinder["wall_ratio_vs_each_setting"] = {
            k: times["pasoro"]["median_s"] / times[k]["median_s"]
            for k in ("felupe", "felupe_1_thread")}
    else:
        cylinder["felupe_skipped"] = reason
        say(reason)
    say("convergence studies")
    convergence = {
        "thick_cylinder": convergence_study(
            "thick_cylinder", [2.0, 1.4] if quick else [2.0, 1.4, 1.0, 0.7],
            CYLINDER_PRESSURE_KPA, mesher=mesher),
        "thick_sphere": convergence_study(
            "thick_sphere", [2.0, 1.5] if quick else [2.0, 1.5, 1.25, 1.0],
            SPHERE_PRESSURE_KPA, mesher=mesher),
    }
    for study in convergence.values():
        study.pop("runs")
        say(f"{study['kind']}: observed order {study['order']:.2f}")
    say("sphere timing")
    sphere = sphere_iteration_timing(1.5 if quick else 0.65, mesher=mesher)
    result = {"quick": quick, "cylinder": cylinder, "convergence": convergence,
              "sphere": sphere}
    result["table"] = format_table(result)
    return result

