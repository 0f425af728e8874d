"""Geometry benchmarks, run by ``pasoro geometry bench`` (results in docs/geometry.md).

Sections (one function each; :func:`run_all` runs all and reports through ``progress``):

* :func:`mesh_benchmark`: the default FAE (3 FAUs) as tetra10 at the default size, timed per
  stage (CAD, meshing with order-2 elevation, writing), with node/element counts and the
  pre-meshing estimate of :mod:`geometry.mesh_budget`; the peer, measured in the same run on
  the same CAD, is gmsh's Delaunay 3D (algorithm 1) against the HXT (10) we use.
  Budget: <= 60 s on 2 cores.
* :func:`geometry.benchmark_molds.molds`: the robot mold set (<= 30 s) and its peer.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path
from typing import Any

from geometry.progress import Progress, heartbeat, quiet

#: Budget of the default FAE tetra10 mesh, s on 2 cores.
MESH_BUDGET_S = 60.0


def _mesh_fae_once(algorithm3d: int, size_mm: float, out: Path | None,
                   progress: Progress, label: str) -> dict[str, Any]:
    import gmsh

    from geometry import mesh, solids
    from geometry.parameters import FAEParameters

    t0 = time.perf_counter()
    with solids.gmsh_session():
        with heartbeat(progress, "bench mesh", 0, 3, f"{label}: CAD"):
            built = solids.build_fae_model(FAEParameters())
        t_cad = time.perf_counter() - t0
        mesh.apply_mesh_size(built, size_mm)
        gmsh.option.setNumber("Mesh.Algorithm3D", algorithm3d)
        t1 = time.perf_counter()
        gmsh.option.setNumber("Mesh.ElementOrder", 2)
        gmsh.option.setNumber("Mesh.SecondOrderLinear", 1)
        with heartbeat(progress, "bench mesh", 1, 3, f"{label}: meshing"):
            gmsh.model.mesh.generate(3)
        t_mesh = time.perf_counter() - t1
        t2 = time.perf_counter()
        if out is not None:
            with heartbeat(progress, "bench mesh", 2, 3, f"{label}: writing"):
                gmsh.option.setNumber("Mesh.MshFileVersion", 4.1)
                gmsh.write(str(out))
        t_write = time.perf_counter() - t2
        types, tags, _ = gmsh.model.mesh.getElements(3)
        n_el = sum(len(t) for ty, t in zip(types, tags, strict=True) if ty == mesh.TET10)
        nodes = len(gmsh.model.mesh.getNodes()[0])
    progress("bench mesh", 3, 3, f"{label}: done")
    return {
        "algorithm3d": algorithm3d,
        "cad_s": t_cad,
        "mesh_s": t_mesh,
        "write_s": t_write,
        "total_s": time.perf_counter() - t0,
        "elements": n_el,
        "nodes": nodes,
    }


def mesh_benchmark(size_mm: float | None = None, peer: bool = True,
                   progress: Progress | None = None) -> dict[str, Any]:
    """Time the default FAE tetra10 mesh (HXT) and, as the peer, gmsh's Delaunay."""
    from geometry import mesh, mesh_budget
    from geometry.parameters import DEFAULT_GEOMETRY

    report = progress or quiet
    size = mesh.DEFAULT_SIZE_MM if size_mm is None else size_mm
    estimate = mesh_budget.estimate_elements(DEFAULT_GEOMETRY, "fae", size, 2,
                                             mesh.WIRE_ELEMENTS)
    with tempfile.TemporaryDirectory() as tmp:
        ours = _mesh_fae_once(10, size, Path(tmp) / "fae.msh", report, "HXT")
    result: dict[str, Any] = {
        "problem": f"default FAE (3 FAUs, coil, channels), tetra10, size {size} mm, "
        f"thin walls t/2, {mesh.WIRE_ELEMENTS} elements around the coil wire",
        "hxt": ours,
        "estimated_elements": round(estimate.total),
        "budget_s": MESH_BUDGET_S,
        "within_budget": ours["total_s"] <= MESH_BUDGET_S,
    }
    if peer:
        other = _mesh_fae_once(1, size, None, report, "Delaunay peer")
        result["delaunay_peer"] = other
        result["mesh_time_ratio_delaunay_over_hxt"] = other["mesh_s"] / ours["mesh_s"]
    return result


def run_all(peer: bool = True, progress: Progress | None = None) -> dict[str, Any]:
    """Every section: ``mesh`` and ``molds``, with the wall time of the whole run."""
    from geometry.benchmark_molds import molds

    start = time.perf_counter()
    report: dict[str, Any] = {"mesh": mesh_benchmark(peer=peer, progress=progress)}
    report["molds"] = molds(progress=progress)
    report["total_s"] = time.perf_counter() - start
    return report
