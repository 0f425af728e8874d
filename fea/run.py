"""Run a validated case on its region: case -> Problem + Job -> ``solve`` -> result rows.

The region comes from the caller (``validation.fea_run`` meshes the built-in verification
geometries with ``geometry.verification`` and reads ``.msh`` files with ``fea.mesh_io``), so
this module needs no mesher. The built-in geometries carry their own supports: symmetry
planes (``x0``: u_x = 0, ``y0``: u_y = 0, ``z0``: u_z = 0) and the cavity pressure (or volume
control) on ``inner``; the block is stretched by prescribed face displacements.

Results are written step by step as each step converges (VTU through the job, the summary
JSON rewritten after each step), so a stopped run keeps every converged step. A failed solve
keeps the last converged state and returns ``converged = false`` with the solver's reason.

Units: the core works in MPa; only the output rows carry kPa (``pressure_kpa``). The mean
deformed inner radius is taken from the deformed cavity volume, not from a nodal mean (the
nodal mean is noisy): quarter ring ``r = sqrt(4 A / pi)``, octant ``r = (6 V / pi)^(1/3)``.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from fea import mapping
from fea.case import COMPONENTS, Case, build_materials
from fea.case_reinforcement import build_reinforcements
from fea.case_rigid import AXIAL, rigid_step_fields
from fea.case_stages import body_holds, body_path, pressure_path, stage_steps
from fea.job import Job
from fea.problem import (
    Fixed,
    Pressure,
    Problem,
    Region,
    Rotation,
    StepResult,
    VolumeControl,
)
from fea.rigid_body import RigidBody

#: Closed-form shape of each built-in geometry with one.
CLOSED_FORM_SHAPE = {"thick_cylinder": "cylinder", "thick_sphere": "sphere"}
#: The boundary whose mean axial displacement is reported as ``elongation_mm``.
TOP = "top"

Progress = Callable[..., None]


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


def _volume_control(case: Case, region: Region) -> VolumeControl | None:
    spec = case.load.volume_control
    if spec is None:
        return None
    boundary = spec.boundary or "inner"
    _check_boundary(region, boundary, "load.volume_control.boundary")
    return VolumeControl(boundary, spec.target_volume_mm3, spec.target_volume_ratio)


def build_problem(case: Case, region: Region) -> Problem:
    """The solver's problem (the physics) for a validated case and its region."""
    kind = case.geometry.kind
    constraints: list[Fixed | Rotation] = []
    loads: list[Pressure] = []
    if kind in CLOSED_FORM_SHAPE:
        axes = "xyz" if kind == "thick_sphere" else "xy"
        constraints = [Fixed(f"{a}0", (i,)) for i, a in enumerate(axes)]
        if case.load.cavity_pressure_mpa is not None:
            loads = [Pressure("inner", case.load.cavity_pressure_mpa)]
    elif kind == "block":
        constraints = list(_block_supports(case))
    else:
        dim = 3 if region.analysis == "3d" else 2
        for i, cavity in enumerate(case.load.cavity or []):
            _check_boundary(region, cavity.boundary, f"load.cavity[{i}].boundary")
            loads.append(Pressure(cavity.boundary, *pressure_path(case.load, cavity.boundary)))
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
                    Rotation(c.boundary, tuple(c.axis), tuple(c.point_mm), c.angle_rad)
                )
    return Problem(
        region=region,
        materials=build_materials(case.material, sorted(region.subdomains)),
        constraints=constraints,
        loads=loads,
        volume_control=_volume_control(case, region),
        reinforcements=build_reinforcements(case.reinforcement, region),
        formulation=case.solver.formulation,
        rigid_bodies=[rb.to_core(body_path(case.load, rb.name), body_holds(case.load, rb.name))
                      for rb in case.rigid_body],
        contacts=[c.to_core() for c in case.contact],
    )


def build_job(case: Case, out_dir: str | Path | None) -> Job:
    """The job controls of a case (steps, Newton limits, solver, VTU output)."""
    return Job(
        steps=stage_steps(case.load),
        max_newton_iterations=case.solver.max_newton_iterations,
        tolerance=case.solver.tolerance,
        linear_solver=case.solver.linear_solver,
        reuse_factorization=case.solver.reuse_factorization,
        stabilize=case.solver.stabilize,
        output_dir=None if out_dir is None else Path(out_dir),
        vtu=case.output.vtu,
        every_step=case.output.every_step,
    )


def radius_from_cavity_volume(kind: str, volume_mm3: float) -> float:
    """Mean inner radius (mm) of the quarter-ring (area per unit thickness) or octant cavity."""
    if kind == "thick_cylinder":
        return math.sqrt(4.0 * volume_mm3 / math.pi)
    if kind == "thick_sphere":
        return (6.0 * volume_mm3 / math.pi) ** (1.0 / 3.0)
    raise ValueError(f"geometry.kind = {kind!r} has no cavity radius")


class MeanAxialDisplacement:
    """Area-weighted mean axial displacement (mm) of one boundary: z in 3D, y in 2D (the
    axisymmetric axis), weighted by the ring area 2 pi r ds in axisymmetry."""

    def __init__(self, region: Region, boundary: str) -> None:
        import skfem

        from fea.system import _elements

        mesh = region.mesh
        facets = np.asarray(region.boundaries[boundary], dtype=np.int64)
        element = skfem.ElementVector(_elements(mesh)[0])  # the solver's dof numbering
        self.basis = mapping.facet_basis(mesh, element, facets, 4)
        self.axis = 2 if mesh.dim() == 3 else 1
        weight = np.asarray(self.basis.dx)
        if region.analysis == "axisymmetric":
            weight = weight * 2.0 * np.pi * np.asarray(self.basis.global_coordinates())[0]
        self.weight = weight

    def __call__(self, u: np.ndarray) -> float:
        value = np.asarray(self.basis.interpolate(u))[self.axis]
        return float((value * self.weight).sum() / self.weight.sum())


def elongation(step: StepResult, top: MeanAxialDisplacement | None,
               rigid_bodies: Sequence[RigidBody] = ()) -> tuple[float, str] | None:
    """``(elongation_mm, elongation_source)`` of a step, or None if the region has no top.

    The one place that decides the source: the axial translation of the first rigid body
    tied to boundary ``top`` (``"rigid_body:NAME"``) wins over the area-weighted mean axial
    displacement of ``top`` (``"top_mean"``).
    """
    states = step.extra.get("rigid_bodies", {})
    for body in rigid_bodies:
        if "top" in body.boundaries and body.name in states:
            state = states[body.name]
            return float(state.translation_mm[AXIAL[state.analysis]]), f"rigid_body:{body.name}"
    if top is None:
        return None
    return top(step.u), "top_mean"


def step_row(case: Case, step: StepResult, top: MeanAxialDisplacement | None = None
             ) -> dict[str, Any]:
    """One JSON-ready row of a converged step (kPa, mm, N, N*mm at this edge)."""
    kind = case.geometry.kind
    row: dict[str, Any] = {
        "load_factor": step.load_factor,
        "newton_iterations": step.newton_iterations,
        "residual_norms": list(step.residual_norms),
    }
    if step.pressures_mpa:  # always a table by cavity, also for one cavity
        row["pressure_kpa"] = {k: v * 1000.0 for k, v in step.pressures_mpa.items()}
    if step.cavity_volumes_mm3:
        row["cavity_volumes_mm3"] = dict(step.cavity_volumes_mm3)
    if kind in CLOSED_FORM_SHAPE:
        radius = radius_from_cavity_volume(kind, step.cavity_volumes_mm3["inner"])
        row["inner_radius_mm"] = radius
        row["inner_stretch"] = radius / case.geometry.inner_radius_mm
    if kind == "block":
        lengths = case.block_lengths_mm
        area = lengths[1] * (lengths[2] if len(lengths) == 3 else 1.0)
        force = float(np.asarray(step.reactions["x1"]).ravel()[0])
        row["stretch"] = 1.0 + step.load_factor * (case.load.stretch - 1.0)
        row["nominal_stress_kpa"] = force / area * 1000.0
    found = elongation(step, top, [rb.to_core() for rb in case.rigid_body])
    if found is not None:
        row["elongation_mm"], row["elongation_source"] = found
    row.update(rigid_step_fields(step.extra.get("rigid_bodies", {})))
    if "stabilization" in step.extra:
        row["stabilization"] = dict(step.extra["stabilization"])
    if "contact" in step.extra:
        row["contact"] = dict(step.extra["contact"])
    row["reactions"] = {k: np.asarray(v).tolist() for k, v in step.reactions.items()}
    return row


def _yeoh_coefficients(problem: Problem):
    from fea.closed_form import YeohCoefficients
    from fea.materials import YeohMaterial

    material = next(iter(problem.materials.values()))
    if len(problem.materials) != 1 or not isinstance(material, YeohMaterial):
        return None
    if not material.incompressible:
        return None  # the closed forms are for the incompressible solid only
    return YeohCoefficients(material.c10_mpa, material.c20_mpa, material.c30_mpa)


def closed_form_error(case: Case, problem: Problem, last: StepResult | None,
                      row: dict[str, Any] | None) -> dict | None:
    """Error of the last step against the closed form (None if the geometry has none)."""
    material = _yeoh_coefficients(problem)
    if material is None or last is None or row is None:
        return None
    kind = case.geometry.kind
    if kind in CLOSED_FORM_SHAPE:
        from fea.closed_form import inner_stretch

        fe = row["inner_stretch"]
        try:
            exact = inner_stretch(
                CLOSED_FORM_SHAPE[kind],
                last.pressures_mpa["inner"],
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

        exact_mpa = float(
            nominal_stress(case.load.mode, row["stretch"], material.c10_mpa, material.c20_mpa,
                           material.c30_mpa)
        )
        fe = row["nominal_stress_kpa"]
        return {
            "quantity": f"nominal stress (kPa), {case.load.mode} at stretch {row['stretch']:.6g}",
            "fe": fe,
            "closed_form": exact_mpa * 1000.0,
            "abs_error": abs(fe - exact_mpa * 1000.0),
            "rel_error": abs(fe - exact_mpa * 1000.0) / abs(exact_mpa * 1000.0),
        }
    return None


def pressure_max_kpa(rows: list[dict[str, Any]]) -> dict[str, float]:
    """Largest pressure (kPa) each cavity reached over the converged steps (with volume
    control: the balloon's limit pressure, if passed)."""
    out: dict[str, float] = {}
    for row in rows:
        for name, value in row.get("pressure_kpa", {}).items():
            out[name] = max(out.get(name, -math.inf), value)
    return out


def _file_sha256(path: str | None) -> str | None:
    """sha256 of the case file's bytes, so a result can be matched to its case text later."""
    import hashlib

    if path is None or not Path(path).is_file():
        return None
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def run_region(
    case: Case,
    region: Region,
    out_dir: str | Path | None,
    *,
    progress: Progress | None = None,
    case_path: str | None = None,
    png: bool | None = None,
    on_step: Callable[[StepResult], None] | None = None,
    mesh_s: float = 0.0,
    files: list[str] | None = None,
) -> dict[str, Any]:
    """Solve ``case`` on ``region``; write results to ``out_dir`` (None: numbers only).

    ``png``: draw ``deformed.png`` (None: the case's ``output.png``; batch callers pass
    False). ``on_step(step)`` runs after the step's files are written. ``files``: files
    already written for this run (the mesh). Returns the summary (``_exit_code`` 1 if the
    solve did not converge).
    """
    from fea.results import render_png, write_summary
    from fea.solve import solve

    start = time.perf_counter() - mesh_s
    problem = build_problem(case, region)
    job = build_job(case, out_dir)
    top = MeanAxialDisplacement(region, TOP) if TOP in region.boundaries else None
    out = None if out_dir is None else Path(out_dir)
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
    rows: list[dict[str, Any]] = []
    summary: dict[str, Any] = {
        "case": case_path,
        "case_sha256": _file_sha256(case_path),
        "geometry": case.geometry.kind,
        "analysis": region.analysis,
        "elements": int(region.mesh.t.shape[1]),
        "nodes": int(region.mesh.doflocs.shape[1]),
        "status": "running",
        "converged": False,
        "message": "running",
        "mesh_s": mesh_s,
        "steps": rows,
    }
    written: list[str] = list(files or [])

    def vtu_files() -> list[str]:  # as fea.results.StepWriter names them
        if out is None or not job.vtu or not rows:
            return []
        numbers = range(1, len(rows) + 1) if job.every_step else [len(rows)]
        return [*(str(out / f"step_{k:03d}.vtu") for k in numbers), str(out / "results.pvd")]

    def files_now() -> list[str]:
        return [*written, *vtu_files()]

    def keep(step: StepResult) -> None:
        rows.append(step_row(case, step, top))
        if out is not None:
            summary["files"] = [*files_now(), str(out / "summary.json")]
            write_summary(out / "summary.json", summary)
        if on_step is not None:
            on_step(step)

    try:
        solution = solve(problem, job, progress=progress, on_step=keep)  # VTU first, then keep
    except KeyboardInterrupt:  # SIGINT, or SIGTERM through the command line
        summary.update({"status": "stopped", "converged": False,
                        "message": f"interrupted after {len(rows)} converged steps",
                        "wall_s": time.perf_counter() - start})
        if out is not None:
            write_summary(out / "summary.json", summary)
        raise
    summary.update({
        "dofs": solution.dofs,
        "linear_solver": solution.linear_solver,
        "status": "converged" if solution.converged else "failed",
        "converged": solution.converged,
        "message": solution.message,
        "newton_iterations_total": solution.newton_iterations_total,
        "solve_s": solution.wall_s,
        "timings": dict(solution.timings),
    })
    if rows:
        summary["pressure_max_kpa"] = pressure_max_kpa(rows)
    error = closed_form_error(case, problem, solution.steps[-1] if solution.steps else None,
                              rows[-1] if rows else None)
    if error is not None:
        summary["error_vs_closed_form"] = error
    draw = case.output.png if png is None else png
    last_vtu = [f for f in vtu_files() if f.endswith(".vtu")][-1:]
    if out is not None and draw and last_vtu:
        try:
            if progress is not None:
                progress("png", 0, 1, "deformed.png")
            written_png = render_png(Path(last_vtu[0]), out / "deformed.png", region.mesh.dim())
            written.append(str(written_png))
        except Exception as exc:  # rendering stacks fail in many ways; keep the run
            summary["png_error"] = f"{type(exc).__name__}: {exc}"
    summary["files"] = files_now() + ([str(out / "summary.json")] if out is not None else [])
    summary["wall_s"] = time.perf_counter() - start
    if out is not None:
        write_summary(out / "summary.json", summary)
    if not solution.converged:
        summary["_exit_code"] = 1
    return summary
