"""3D FAU with the embedded coil: Newton iterations with and without the wire.

The FAU solid of ``geometry.solids`` without the wire volume (the coil is not meshed), meshed
coarsely with tetra10, and the coil as 2-node truss cells along the helix's centre line
(``fea.embedded``). Two solves at the same initial load steps: silicone alone, and silicone
with the embedded steel coil. Reported: DOFs, Newton iterations, s per iteration, and the mean
axial displacement of ``top`` and the max radial displacement at the last converged pressure.

Run: ``python -m validation.studies.coil_embedded_3d [--size-mm 5] [--pressure-kpa 45]``.
"""

from __future__ import annotations

import argparse
import json
import math
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

from fea.embedded import Reinforcement
from fea.job import Job
from fea.materials.library import get_material
from fea.mesh_io import read_msh
from fea.problem import Fixed, Pressure, Problem, Region
from fea.solve import solve
from geometry import mesh as gmesh
from geometry import solids
from geometry.parameters import FAEParameters

SILICONE = "dragon-skin-10-medium"
#: truss cells per helix turn (~3.5 mm cells on the 26.5 mm coil)
CELLS_PER_TURN = 24


def write_fau_without_wire(fae: FAEParameters, size_mm: float, thin_elements: int,
                           path: Path, fold_size_mm: float | None = None) -> dict[str, Any]:
    """The FAU's tetra10 mesh without the coil volume (same sizing rules as geometry's;
    ``fold_size_mm``: the element size in the thin expansion zones instead of
    wall / thin_elements, for a coarser mesh)."""
    import gmsh

    with solids.gmsh_session():
        parts = solids._stack(fae)
        gmsh.model.occ.remove([(3, t) for t in parts.coils], recursive=True)
        built = solids._assemble("fau", {"silicone": [parts.envelope]},
                                 {f"L{k}": t for k, t in parts.air.items()}, 0.0, fae.height_mm)
        built = solids._annotate(built, fae.fau, parts.fold_zones, {}, {})
        if fold_size_mm is not None:
            built.thin_wall_mm = fold_size_mm * thin_elements
        gmesh.apply_mesh_size(built, size_mm, thin_elements, wire_elements=5)
        return gmesh.generate(built, 3, path).as_dict()


def helix_lines(fae: FAEParameters) -> tuple[np.ndarray, np.ndarray]:
    """The coil's centre line (the same helix as ``geometry.solids``) as 2-node cells."""
    fau = fae.fau
    rc, pitch = fau.coil_diameter_mm / 2, fau.coil_pitch_mm
    z0, _ = fau.coil_z_range_mm
    n = max(math.ceil(fau.coil_turns * CELLS_PER_TURN), 8)
    theta = np.linspace(0.0, 2 * math.pi * fau.coil_turns, n + 1)
    pts = np.vstack([rc * np.cos(theta), rc * np.sin(theta), z0 + pitch * theta / (2 * math.pi)])
    i = np.arange(n)
    return pts, np.stack([i, i + 1], axis=1)


def solve_case(region: Region, fae: FAEParameters, coil: bool, pressure_kpa: float,
               steps: int) -> dict[str, Any]:
    d = fae.fau.wire_diameter_mm
    rf = ([Reinforcement("coil", math.pi * d * d / 4,
                         get_material("steel").youngs_modulus_mpa)] if coil else [])
    problem = Problem(region=region, materials={"*": get_material(SILICONE)},
                      constraints=[Fixed("base", (0, 1, 2))],
                      loads=[Pressure("cavity_L1", pressure_kpa / 1000.0)],
                      reinforcements=rf)
    t0 = time.perf_counter()
    sol = solve(problem, Job(steps=steps))
    wall = time.perf_counter() - t0
    out: dict[str, Any] = {
        "coil": coil, "converged": sol.converged, "message": sol.message, "dofs": sol.dofs,
        "newton_iterations": sol.newton_iterations_total, "steps": len(sol.steps),
        "wall_s": wall, "s_per_iteration": wall / max(sol.newton_iterations_total, 1),
        "iterations_per_step": [s.newton_iterations for s in sol.steps],
        "timings": sol.timings,
    }
    if sol.steps:
        st = sol.steps[-1]
        u = st.u.reshape(-1, 3).T  # interleaved dofs (3 n) -> (3, n) per node
        Xn = sol.basis_u.doflocs[:, 0::3]
        top = np.unique(region.mesh.facets[:, region.boundaries["top"]])
        r = np.hypot(Xn[0], Xn[1])
        ur = (u[0] * Xn[0] + u[1] * Xn[1]) / np.maximum(r, 1e-12)
        out["pressure_kpa"] = st.pressures_mpa["cavity_L1"] * 1000.0
        out["top_mean_uz_mm"] = float(u[2][top].mean())
        out["max_radial_mm"] = float(ur.max())
    return out


def _plain(value: Any) -> Any:
    """JSON for numpy scalars."""
    return value.item() if isinstance(value, np.generic) else str(value)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m validation.studies.coil_embedded_3d")
    ap.add_argument("--size-mm", type=float, default=5.0)
    ap.add_argument("--thin-elements", type=int, default=1)
    ap.add_argument("--pressure-kpa", type=float, default=45.0)
    ap.add_argument("--steps", type=int, default=9)
    ap.add_argument("--fold-size-mm", type=float, default=None,
                    help="element size in the expansion zones (default: wall / thin elements)")
    ap.add_argument("--only", choices=("silicone", "coil"), default=None,
                    help="run one of the two cases")
    args = ap.parse_args(argv)
    fae = FAEParameters(layers=1)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "fau_3d.msh"
        report = write_fau_without_wire(fae, args.size_mm, args.thin_elements, path,
                                        args.fold_size_mm)
        region = read_msh(path, analysis="3d")
    region.lines = {"coil": helix_lines(fae)}
    res = {"mesh": {k: report[k] for k in ("nodes", "elements", "min_scaled_jacobian")}}
    cases = {"silicone": (False,), "coil": (True,)}.get(args.only, (False, True))
    for coil in cases:
        res["with_coil" if coil else "silicone_alone"] = solve_case(
            region, fae, coil, args.pressure_kpa, args.steps)
        print(json.dumps(res, indent=1, default=_plain), flush=True)
    if len(cases) == 2:
        a, b = res["silicone_alone"], res["with_coil"]
        res["iteration_ratio"] = b["newton_iterations"] / max(a["newton_iterations"], 1)
    print(json.dumps(res, indent=1, default=_plain))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
