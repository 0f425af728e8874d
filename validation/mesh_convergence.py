"""Mesh convergence of the FEA meshes (issue 10 item 3): the shipped mesh against one refinement.

For the FAE in 3D (all cavities 0 -> 45 kPa, rigid top, embedded steel coil) the study
compares the last step's elongation; for the robot (group 1 at 0 -> 40 kPa, moving platform
free) the platform's bending angle alpha. The criterion is a change below 2 % from the
shipped mesh to the refined one. Runs through the public API only: ``validation.parts``
meshes the ``[part]``, ``validation.cli.fea.case_from_dict`` validates the case and
``validation.fea_run.run_case`` solves it.

    python -m validation.mesh_convergence [--part fae|robot|both] [--out DIR]

Heavy (minutes per solve on 2 cores): a study, not a test. The table goes to
docs/fea-meshes.md.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path
from typing import Any

#: (label, [part] settings): the shipped mesh and one refinement (sizes / 1.5, 3 elements
#: through the membranes).
MESHES = (
    ("shipped", {"size_mm": 3.0, "thin_elements": 2}),
    ("refined", {"size_mm": 2.0, "thin_elements": 3}),
)
TOLERANCE = 0.02


def fae_case(mesh: dict[str, Any], pressure_kpa: float = 45.0) -> dict[str, Any]:
    """The FAE at ``pressure_kpa`` in every cavity, base fixed, top a free rigid body."""
    from geometry.parameters import DEFAULT_GEOMETRY

    H = DEFAULT_GEOMETRY.fae.height_mm
    return {
        "part": {"kind": "fae", "analysis": "3d", **mesh},
        "material": {"name": "dragon-skin-10-medium"},
        "load": {"steps": 10, "cavity": [
            {"boundary": f"cavity_L{j}", "pressure_kpa": pressure_kpa} for j in (1, 2, 3)]},
        "constraint": [{"kind": "fixed", "boundary": "base"}],
        "rigid_body": [{"name": "top", "boundary": "top",
                        "reference_point_mm": [0.0, 0.0, H], "mode": "free"}],
        "reinforcement": [{"group": "coil", "diameter_mm": 1.0, "material": "steel"}],
        "output": {"vtu": False},
    }


def robot_case(mesh: dict[str, Any], pressure_kpa: float = 40.0) -> dict[str, Any]:
    """The robot with FAE 1's three cavities at ``pressure_kpa`` (the one-group case of
    ``validation/cases/robot_one_group.toml`` when it lands); base fixed; the moving platform
    a free rigid body on the three FAEs' top faces."""
    from geometry.parameters import DEFAULT_GEOMETRY

    H = DEFAULT_GEOMETRY.fae.height_mm
    return {
        "part": {"kind": "robot", "analysis": "3d", **mesh},
        "material": {"name": "dragon-skin-10-medium"},
        "load": {"steps": 10, "cavity": [
            {"boundary": f"cavity_E1_L{j}", "pressure_kpa": pressure_kpa} for j in (1, 2, 3)]},
        "constraint": [{"kind": "fixed", "boundary": "base"}],
        "rigid_body": [{"name": "platform_moving", "boundaries": ["top_E1", "top_E2", "top_E3"],
                        "reference_point_mm": [0.0, 0.0, H], "mode": "free"}],
        "reinforcement": [{"group": "coil", "diameter_mm": 1.0, "material": "steel"}],
        "output": {"vtu": False},
    }


def _last(result: dict[str, Any], key: str) -> float:
    steps = result.get("steps") or result.get("rows") or []
    if not steps:
        raise RuntimeError("the solve kept no converged step")
    last = steps[-1]
    if key == "elongation_mm":
        return float(last["elongation_mm"])
    bodies = last["rigid_bodies"]
    if isinstance(bodies, list):
        bodies = {b["name"]: b for b in bodies}
    return float(bodies["platform_moving"]["alpha_deg"])


def run(part: str, out: Path, cache: Path, progress=None) -> dict[str, Any]:
    """Solve ``part`` on both meshes; return the table rows and the relative change."""
    from validation.cli.fea import case_from_dict
    from validation.fea_run import run_case
    from validation.parts import resolve_part

    build, key = (fae_case, "elongation_mm") if part == "fae" else (robot_case, "alpha_deg")
    rows = []
    for label, mesh in MESHES:
        case_dict, info = resolve_part(build(mesh), out, cache, progress)
        case = case_from_dict(case_dict, out)
        t0 = time.perf_counter()
        result = run_case(case, out / f"{part}_{label}", progress, png=False)
        rows.append({"mesh": label, **mesh, "elements": info["elements"],
                     "nodes": info["nodes"], key: _last(result, key),
                     "solve_s": time.perf_counter() - t0})
    a, b = rows[0][key], rows[1][key]
    change = abs(b - a) / max(abs(b), 1e-12)
    return {"part": part, "quantity": key, "rows": rows, "relative_change": change,
            "passes": change < TOLERANCE and math.isfinite(change)}


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m validation.mesh_convergence")
    p.add_argument("--part", choices=["fae", "robot", "both"], default="both")
    p.add_argument("--out", default="mesh-convergence", help="output directory")
    args = p.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    from validation.edge.progress import ProgressRenderer

    parts_ = ["fae", "robot"] if args.part == "both" else [args.part]
    results = []
    with ProgressRenderer() as progress:
        for part in parts_:
            results.append(run(part, out, out / "meshes", progress))
    print(json.dumps(results, indent=2))
    return 0 if all(r["passes"] for r in results) else 1


if __name__ == "__main__":
    sys.exit(main())
