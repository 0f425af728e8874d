"""One design point end to end: case dict -> mesh -> solve -> metrics (runs on a Dask worker).

Metrics of every point (units: mm, kPa, mm^3, s):

* ``converged``, ``message``, ``steps``, ``newton_iterations``, ``dofs``;
* ``pressure_max_kpa``: the highest cavity pressure of a converged step (under volume control
  the balloon limit; under pressure control the last pressure reached);
* ``elongation_mm``: the case's elongation at the last converged step (a rigid top's axial
  translation, else the mean axial displacement of ``top``; ``elongation_source`` says
  which), and
  ``elongation_mm_at_<P>kpa`` interpolated in the converged steps for each requested pressure
  (None beyond the last converged pressure: never extrapolated);
* ``max_principal_stretch``: the largest principal stretch at any quadrature point;
* ``radial_bulge_mm``: the largest radial displacement of any node (r from the z axis in 3D,
  x = r in axisymmetry);
* ``silicone_volume_mm3``: the undeformed solid volume (axisymmetric: 2 pi r dA);
* ``wall_s``: the point's wall time on its worker.

:func:`evaluate` never raises for a point that fails: it returns ``status = 'failed'`` with
the reason, so one bad point never stalls a study.
"""

from __future__ import annotations

import os
import socket
import time
import traceback
from pathlib import Path
from typing import Any

import numpy as np


def _label(pressure_kpa: float) -> str:
    return f"elongation_mm_at_{pressure_kpa:g}kpa".replace(".", "p")


def _max_principal_stretch(solution: Any, u: np.ndarray) -> float:
    from fea.forms import deformation_gradient, point_data

    pd = point_data(solution.basis_u, solution.problem.region.analysis)
    F = deformation_gradient(pd, u)
    C = np.einsum("...ki,...kj->...ij", F, F)
    return float(np.sqrt(np.max(np.linalg.eigvalsh(C))))


def _radial_bulge(solution: Any, u: np.ndarray) -> float:
    region = solution.problem.region
    X = np.asarray(solution.basis_u.doflocs)  # (dim, ndofs): component rows interleaved
    dim = region.mesh.dim()
    nodes = X[:, ::dim]
    U = u.reshape(-1, dim).T
    if region.analysis == "3d":
        r0 = np.hypot(nodes[0], nodes[1])
        r1 = np.hypot(nodes[0] + U[0], nodes[1] + U[1])
    else:
        r0, r1 = nodes[0], nodes[0] + U[0]
    return float(np.max(r1 - r0))


def _solid_volume(solution: Any) -> float:
    from fea.forms import point_data

    return float(np.sum(point_data(solution.basis_u, solution.problem.region.analysis).weight))


def point_metrics(solution: Any, elongation_at_kpa: list[float]) -> dict[str, Any]:
    """The metrics of a solved point (see the module docstring)."""
    from fea.run import MeanAxialDisplacement, elongation

    region = solution.problem.region
    steps = solution.steps
    pressures = [max(s.pressures_mpa.values()) * 1000.0 if s.pressures_mpa else 0.0
                 for s in steps]
    metrics: dict[str, Any] = {
        "converged": bool(solution.converged),
        "message": solution.message,
        "steps": len(steps),
        "newton_iterations": int(solution.newton_iterations_total),
        "dofs": int(solution.dofs),
        "pressure_max_kpa": max(pressures) if pressures else 0.0,
        "silicone_volume_mm3": _solid_volume(solution),
    }
    if not steps:
        return metrics
    last = steps[-1].u
    metrics["max_principal_stretch"] = _max_principal_stretch(solution, last)
    metrics["radial_bulge_mm"] = _radial_bulge(solution, last)
    top = MeanAxialDisplacement(region, "top") if "top" in region.boundaries else None
    found = [elongation(s, top, solution.problem.rigid_bodies) for s in steps]
    if all(f is not None for f in found):
        values = [f[0] for f in found]
        metrics["elongation_mm"] = values[-1]
        metrics["elongation_source"] = found[-1][1]
        curve_p = np.array([0.0, *pressures])
        curve_e = np.array([0.0, *values])
        for p in elongation_at_kpa:
            value = None
            if p <= curve_p.max() + 1e-9:
                order = np.argsort(curve_p)
                value = float(np.interp(p, curve_p[order], curve_e[order]))
            metrics[_label(p)] = value
    return metrics


def check_case(case: dict[str, Any], base_dir: str) -> None:
    """A point's case must be a valid case file (``ValueError`` naming the key), checked
    without meshing: a ``[part]`` table and its geometry are validated, and the rest of the
    case is checked against the mesh the part will become."""
    from validation.cli.fea import case_from_dict
    from validation.edge import errors
    from validation.parts import PartSpec, part_parameters

    if "part" in case:
        if "geometry" in case:
            raise ValueError("geometry is not allowed together with part: [part] makes the mesh")
        spec = errors.validate(PartSpec, case["part"], prefix="part")
        part_parameters(spec, Path(base_dir))
        case = {k: v for k, v in case.items() if k != "part"}
        case["geometry"] = {"kind": "mesh", "file": "part.msh", "analysis": spec.analysis}
    case_from_dict(case, base_dir=base_dir)


def solve_case(case_dict: dict[str, Any], base_dir: str, workdir: str | None) -> Any:
    """Mesh and solve a case dict (no pictures, no files but the mesh); the fea adapter.

    A ``[part]`` is meshed by :func:`validation.parts.resolve_part` into the study's shared
    mesh cache (``<out>/meshes``, next to ``<out>/points/<key>``), so points with the same
    geometry mesh once."""
    from fea import solve
    from fea.run import build_job, build_problem
    from validation.cli.fea import case_from_dict
    from validation.fea_run import case_region
    from validation.parts import resolve_part

    cache = None if workdir is None else Path(workdir).parent.parent / "meshes"
    case_dict, _ = resolve_part(case_dict, base_dir, cache)
    case = case_from_dict(case_dict, base_dir=base_dir)
    mesh_path = None
    if workdir is not None and case.geometry.kind != "mesh":
        Path(workdir).mkdir(parents=True, exist_ok=True)
        mesh_path = Path(workdir) / "mesh.msh"
    region = case_region(case, mesh_path)
    return solve(build_problem(case, region), build_job(case, None))


def evaluate(case_dict: dict[str, Any], base_dir: str, elongation_at_kpa: list[float],
             workdir: str | None = None) -> dict[str, Any]:
    """Run one point; ``{"status", "metrics", "error", "wall_s", "worker"}`` (never raises)."""
    start = time.perf_counter()
    worker = f"{socket.gethostname()}:{os.getpid()}"
    try:
        solution = solve_case(case_dict, base_dir, workdir)
        metrics = point_metrics(solution, elongation_at_kpa)
        status = "done" if solution.converged else "failed"
        error = None if solution.converged else f"solve did not converge: {solution.message}"
    except (ValueError, RuntimeError, ArithmeticError, OSError, MemoryError) as exc:
        metrics, status = {}, "failed"
        error = f"{type(exc).__name__}: {exc}"
    except Exception as exc:  # a bug in one point must not stall the study; keep the trace
        metrics, status = {}, "failed"
        error = f"{type(exc).__name__}: {exc}\n{traceback.format_exc(limit=5)}"
    wall = time.perf_counter() - start
    metrics["wall_s"] = wall
    return {"status": status, "metrics": metrics, "error": error, "wall_s": wall,
            "worker": worker}
