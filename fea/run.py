"""Run a case: case file -> tagged region -> :class:`fea.problem.Problem` -> ``solve`` -> results.

The built-in geometries carry their own supports: symmetry planes (``x0``: u_x = 0,
``y0``: u_y = 0, ``z0``: u_z = 0) and the cavity pressure on ``inner``; the block is stretched
by prescribed face displacements. A failed solve still writes the last converged state and
returns ``converged = false`` with the solver's reason (exit code 1 on the command line).

The mean deformed inner radius is taken from the deformed cavity volume, not from a nodal
mean (DESIGN.md: the nodal mean is noisy): quarter ring ``r = sqrt(4 A / pi)``, octant
``r = (6 V / pi)^(1/3)``.
"""

from __future__ import annotations

import math
import time
from pathlib import Path
from typing import Any

import numpy as np

from fea.case import COMPONENTS, Case, build_materials
from fea.case_rigid import rigid_step_fields
from fea.problem import Fixed, Pressure, Problem, Region, Rotation, Solution

#: Closed-form shape of each built-in geometry with one.
CLOSED_FORM_SHAPE = {"thick_cylinder": "cylinder", "thick_sphere": "sphere"}


def build_region(case: Case, mesh_path: str | Path | None = None) -> Region:
    """Mesh (built-in kinds) or read (``mesh``) the case's geometry; keep the .msh at mesh_path."""
    from fea import geometries
    from fea.mesh_io import read_msh

    g = case.geometry
    if g.kind == "mesh":
        return read_msh(case.mesh_file, analysis=g.analysis)
    params: dict[str, Any] = {"size_mm": case.mesh.size_mm, "order": case.mesh.order,
                              "layout": case.mesh.layout}
    if g.kind == "block":
        params["lengths_mm"] = case.block_lengths_mm
    else:
        params["inner_radius_mm"] = g.inner_radius_mm
        params["outer_radius_mm"] = g.outer_radius_mm
    return geometries.build_region(g.kind, path=mesh_path, **params)


def _block_supports(case: Case) -> list[Fixed]:
    """Symmetry supports on the 0-faces and the prescribed stretch on the 1-faces."""
    lengths = case.block_lengths_mm
    dim = len(lengths)
    stretch, mode = float(case.load.stretch), case.load.mode
    supports = [Fixed(f"{a}0", (i,)) for i, a in enumerate("xyz"[:dim])]
    supports.append(Fixed("x1", (0,), (stretch - 1.0) * lengths[0]))
    if mode == "equibiaxial":
        supports.append(Fixed("y1", (1,), (stretch - 1.0) * lengths[1]))
    elif mode == "pure_shear" and dim == 3:
        supports.append(Fixed("y1", (1,), 0.0))  # lambda_2 = 1; plane strain has it built in
    return supports


def _check_boundary(region: Region, name: str, key: str) -> None:
    if name not in region.boundaries:
        raise ValueError(
            f"{key} = {name!r} is not allowed: the mesh has boundaries {sorted(region.boundaries)}"
        )


def build_problem(case: Case, region: Region) -> Problem:
    """The solver's problem for a validated case and its region (loads converted kPa -> MPa)."""
    kind = case.geometry.kind
    constraints: list[Fixed | Rotation] = []
    loads: list[Pressure] = []
    if kind in CLOSED_FORM_SHAPE:
        axes = "xyz" if kind == "thick_sphere" else "xy"
        constraints = [Fixed(f"{a}0", (i,)) for i, a in enumerate(axes)]
        loads = [Pressure("inner", case.load.cavity_pressure_kpa / 1000.0)]
    elif kind == "block":
        constraints = list(_block_supports(case))
    else:
        dim = 3 if region.analysis == "3d" else 2
        for i, cavity in enumerate(case.load.cavity or []):
            _check_boundary(region, cavity.boundary, f"load.cavity[{i}].boundary")
            loads.append(Pressure(cavity.boundary, cavity.pressure_kpa / 1000.0))
        for i, c in enumerate(case.constraint):
            _check_boundary(region, c.boundary, f"constraint[{i}].boundary")
            if c.kind == "fixed":
                names = COMPONENTS[region.analysis]
                wanted = c.components if c.components is not None else list(names)[:dim]
                unknown = [x for x in wanted if x not in names]
                if unknown:
                    raise ValueError(
                        f"constraint[{i}].components = {c.components} is not allowed: a "
                        f"{region.analysis} analysis has components {sorted(names)}"
                    )
                comps = tuple(sorted({names[x] for x in wanted}))
                constraints.append(Fixed(c.boundary, comps, c.displacement_mm))
            else:
                constraints.append(
                    Rotation(c.boundary, tuple(c.axis), tuple(c.point_mm),
                             math.radians(c.angle_deg))
                )
    return Problem(
        region=region,
        materials=build_materials(case.material, sorted(region.subdomains)),
        constraints=constraints,
        loads=loads,
        formulation=case.solver.formulation,
        steps=case.load.steps,
        max_newton_iterations=case.solver.max_newton_iterations,
        tolerance=case.solver.tolerance,
        linear_solver=case.solver.linear_solver,
        rigid_bodies=[rb.to_core() for rb in case.rigid_body],
    )


def radius_from_cavity_volume(kind: str, volume_mm3: float) -> float:
    """Mean inner radius (mm) of the quarter-ring (area per unit thickness) or octant cavity."""
    if kind == "thick_cylinder":
        return math.sqrt(4.0 * volume_mm3 / math.pi)
    if kind == "thick_sphere":
        return (6.0 * volume_mm3 / math.pi) ** (1.0 / 3.0)
    raise ValueError(f"geometry.kind = {kind!r} has no cavity radius")


def _yeoh_coefficients(case: Case, problem: Problem):
    from fea.closed_form import YeohCoefficients
    from fea.materials import YeohMaterial

    material = next(iter(problem.materials.values()))
    if len(problem.materials) != 1 or not isinstance(material, YeohMaterial):
        return None
    if not material.incompressible:
        return None  # the closed forms are for the incompressible solid only
    return YeohCoefficients(material.c10_mpa, material.c20_mpa, material.c30_mpa)


def step_rows(case: Case, solution: Solution) -> list[dict[str, Any]]:
    """One JSON-ready row per converged step (kPa, mm, N at this edge)."""
    kind = case.geometry.kind
    analysis = solution.problem.region.analysis
    rows = []
    for step in solution.steps:
        row: dict[str, Any] = {
            "load_factor": step.load_factor,
            "newton_iterations": step.newton_iterations,
            "residual_norms": list(step.residual_norms),
        }
        if step.pressures_mpa:
            row["pressure_kpa"] = (
                next(iter(step.pressures_mpa.values())) * 1000.0
                if len(step.pressures_mpa) == 1
                else {k: v * 1000.0 for k, v in step.pressures_mpa.items()}
            )
        if step.cavity_volumes_mm3:
            row["cavity_volumes_mm3"] = dict(step.cavity_volumes_mm3)
        if kind in CLOSED_FORM_SHAPE:
            volume = step.cavity_volumes_mm3["inner"]
            radius = radius_from_cavity_volume(kind, volume)
            row["inner_radius_mm"] = radius
            row["inner_stretch"] = radius / case.geometry.inner_radius_mm
        if kind == "block":
            lengths = case.block_lengths_mm
            area = lengths[1] * (lengths[2] if len(lengths) == 3 else 1.0)
            force = float(np.asarray(step.reactions["x1"]).ravel()[0])
            row["stretch"] = 1.0 + step.load_factor * (case.load.stretch - 1.0)
            row["nominal_stress_kpa"] = force / area * 1000.0
        row["reactions"] = {k: np.asarray(v).tolist() for k, v in step.reactions.items()}
        row.update(rigid_step_fields(step.rigid_bodies, analysis, case.rigid_body))
        rows.append(row)
    return rows


def closed_form_error(case: Case, problem: Problem, rows: list[dict]) -> dict | None:
    """Error of the last step against the closed form (None if the geometry has none)."""
    material = _yeoh_coefficients(case, problem)
    if material is None or not rows:
        return None
    last = rows[-1]
    kind = case.geometry.kind
    if kind in CLOSED_FORM_SHAPE:
        from fea.closed_form import inner_stretch

        fe = last["inner_stretch"]
        try:
            exact = inner_stretch(
                CLOSED_FORM_SHAPE[kind],
                last["pressure_kpa"] / 1000.0,
                material,
                case.geometry.inner_radius_mm,
                case.geometry.outer_radius_mm,
            )
        except ValueError as exc:  # beyond the closed form's range: report, don't fail
            return {"quantity": "inner stretch a/A", "fe": fe, "closed_form": None,
                    "note": str(exc)}
        return {
            "quantity": "inner stretch a/A at the last step's pressure",
            "fe": fe,
            "closed_form": exact,
            "abs_error": abs(fe - exact),
            "rel_error_of_stretch_minus_1": abs(fe - exact) / abs(exact - 1.0),
        }
    if kind == "block":
        from fea.materials.homogeneous import nominal_stress

        exact = float(
            nominal_stress(case.load.mode, last["stretch"], material.c10_mpa, material.c20_mpa,
                           material.c30_mpa)
        ) * 1000.0
        fe = last["nominal_stress_kpa"]
        return {
            "quantity": f"nominal stress (kPa), {case.load.mode} at stretch {last['stretch']:.6g}",
            "fe": fe,
            "closed_form": exact,
            "abs_error": abs(fe - exact),
            "rel_error": abs(fe - exact) / abs(exact),
        }
    return None


def run_case(
    case: Case,
    out_dir: str | Path | None,
    progress: bool = True,
    case_path: str | None = None,
) -> dict[str, Any]:
    """Solve ``case`` and write its results to ``out_dir`` (None: numbers only)."""
    from fea.problem import solve
    from fea.results import write_results

    start = time.perf_counter()
    mesh_path = None
    if out_dir is not None:
        Path(out_dir).mkdir(parents=True, exist_ok=True)
        if case.geometry.kind != "mesh":
            mesh_path = Path(out_dir) / "mesh.msh"
    region = build_region(case, mesh_path)
    problem = build_problem(case, region)
    mesh_s = time.perf_counter() - start
    solution = solve(problem, progress=progress)
    rows = step_rows(case, solution)
    summary: dict[str, Any] = {
        "case": case_path,
        "geometry": case.geometry.kind,
        "analysis": region.analysis,
        "elements": int(region.mesh.t.shape[1]),
        "nodes": int(region.mesh.doflocs.shape[1]),
        "dofs": solution.dofs,
        "linear_solver": solution.linear_solver,
        "converged": solution.converged,
        "message": solution.message,
        "newton_iterations_total": solution.newton_iterations_total,
        "mesh_s": mesh_s,
        "solve_s": solution.wall_s,
        "timings": dict(solution.timings),
        "steps": rows,
    }
    error = closed_form_error(case, problem, rows)
    if error is not None:
        summary["error_vs_closed_form"] = error
    files: list[str] = []
    if out_dir is not None:
        written = write_results(
            solution, out_dir, summary, every_step=case.output.every_step,
            vtu=case.output.vtu, png=case.output.png, progress=progress,
        )
        files = ([str(mesh_path)] if mesh_path else []) + written["files"]
        if written["png_error"]:
            summary["png_error"] = written["png_error"]
    summary["files"] = files
    summary["wall_s"] = time.perf_counter() - start
    if out_dir is not None:
        from fea.results import write_summary

        write_summary(Path(out_dir) / "summary.json", summary)  # again, now with wall_s
    if not solution.converged:
        summary["_exit_code"] = 1
    return summary
