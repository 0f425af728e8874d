"""Mesh convergence of the FEA meshes (issue 10 item 3): the shipped mesh against one refinement.

The shipped cases themselves are solved, on their own ``[part]`` mesh and on one refinement
(``REFINE``): ``fae_3d`` (all cavities 0 -> 45 kPa, rigid top, embedded steel coil; the last
step's elongation) and ``robot_one_group`` (group 1 at 0 -> 40 kPa, moving platform free;
its bending angle alpha). The criterion is a change below 2 % from the shipped mesh to the
refined one. Runs through the public API only: ``validation.parts`` meshes the ``[part]``,
``validation.cli.fea.case_from_dict`` validates the case and ``validation.fea_run.run_case``
solves it.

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

#: The shipped cases studied and the quantity compared.
CASES = {"fae": ("fae_3d", "elongation_mm"), "robot": ("robot_one_group", "alpha_deg")}
#: One refinement of the shipped ``[part]``: the membranes' ring size halved, the hoop
#: direction (the membranes keep their two elements through the thickness; the bulk's
#: ``size_mm`` is kept, as a 2/3 size made the robot too big for 24 GB).
REFINE = {"size_mm": 1.0, "ring_size_mm": 1 / 2}
TOLERANCE = 0.02


def meshes(case: dict[str, Any]) -> list[tuple[str, dict[str, Any]]]:
    """(label, [part] table) of the shipped mesh and its refinement."""
    from geometry.fea_mesh import DEFAULT_SIZE_MM, RING_FACTOR

    part = dict(case["part"])
    size = float(part.get("size_mm", DEFAULT_SIZE_MM))
    ring = float(part.get("ring_size_mm") or RING_FACTOR * size)
    refined = {**part, "size_mm": size * REFINE["size_mm"],
               "ring_size_mm": ring * REFINE["ring_size_mm"]}
    return [("shipped", {**part, "size_mm": size, "ring_size_mm": ring}), ("refined", refined)]


def shipped_case(name: str) -> dict[str, Any]:
    """The shipped case file ``validation/cases/NAME.toml`` as a dict (no VTU output)."""
    from validation.edge import files
    from validation.shipped_cases import case_file

    case = files.read_toml("case", case_file(name))
    case["output"] = {**case.get("output", {}), "vtu": False}
    return case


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
    """Solve ``part``'s shipped case on both meshes; the table rows and the relative change.
    Each row is written to ``out/PART_rows.json`` as soon as its solve ends."""
    from validation.cli.fea import case_from_dict
    from validation.fea_run import run_case
    from validation.parts import resolve_part

    name, key = CASES[part]
    base = shipped_case(name)
    rows = []
    for label, mesh in meshes(base):
        case_dict, info = resolve_part({**base, "part": mesh}, out, cache, progress)
        case = case_from_dict(case_dict, out)
        t0 = time.perf_counter()
        result = run_case(case, out / f"{part}_{label}", progress, png=False)
        rows.append({"mesh": label, "size_mm": mesh["size_mm"],
                     "ring_size_mm": mesh["ring_size_mm"], "elements": info["elements"],
                     "nodes": info["nodes"], "dofs": result.get("dofs"),
                     "status": result.get("status"), key: _last(result, key),
                     "solve_s": time.perf_counter() - t0})
        (out / f"{part}_rows.json").write_text(json.dumps(rows, indent=2) + "\n")
    a, b = rows[0][key], rows[1][key]
    change = abs(b - a) / max(abs(b), 1e-12)
    return {"part": part, "case": name, "quantity": key, "rows": rows,
            "relative_change": change,
            "passes": change < TOLERANCE and math.isfinite(change)
            and all(r["status"] == "converged" for r in rows)}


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
