"""Geometry benchmarks: ``python -m geometry.benchmark [--json]`` or ``pasoro geometry bench``.

Sections (one function each; ``main`` runs all):

* ``mesh_benchmark``: the default FAE (3 FAUs) as tetra10 at the default size, timed per
  stage (CAD, meshing, order-2 elevation and writing), with node/element counts; the peer,
  measured in the same run on the same CAD, is gmsh's default 3D algorithm (Delaunay, 1)
  against the one we use (HXT, 10). Budget: <= 60 s on 2 cores.
* molds: ``molds_benchmark`` here or ``geometry.benchmark_molds.molds`` (molds part; robot
  mold set, <= 30 s).
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path
from typing import Any


def _mesh_fae_once(algorithm3d: int, size_mm: float, out: Path | None) -> dict[str, Any]:
    import gmsh

    from geometry import mesh, solids
    from geometry.parameters import FAEParameters

    t0 = time.perf_counter()
    with solids.gmsh_session():
        built = solids.build_fae_model(FAEParameters())
        t_cad = time.perf_counter() - t0
        mesh.apply_mesh_size(built, size_mm)
        gmsh.option.setNumber("Mesh.Algorithm3D", algorithm3d)
        t1 = time.perf_counter()
        gmsh.option.setNumber("Mesh.ElementOrder", 2)
        gmsh.option.setNumber("Mesh.SecondOrderLinear", 1)
        gmsh.model.mesh.generate(3)
        t_mesh = time.perf_counter() - t1
        t2 = time.perf_counter()
        if out is not None:
            gmsh.option.setNumber("Mesh.MshFileVersion", 4.1)
            gmsh.write(str(out))
        t_write = time.perf_counter() - t2
        types, tags, _ = gmsh.model.mesh.getElements(3)
        n_el = sum(len(t) for ty, t in zip(types, tags, strict=True) if ty == mesh.TET10)
        nodes = len(gmsh.model.mesh.getNodes()[0])
    return {
        "algorithm3d": algorithm3d,
        "cad_s": t_cad,
        "mesh_s": t_mesh,
        "write_s": t_write,
        "total_s": time.perf_counter() - t0,
        "elements": n_el,
        "nodes": nodes,
    }


def mesh_benchmark(size_mm: float | None = None, peer: bool = True) -> dict[str, Any]:
    """Time the default FAE tetra10 mesh (HXT) and, as the peer, gmsh's Delaunay."""
    from geometry import mesh

    size = mesh.DEFAULT_SIZE_MM if size_mm is None else size_mm
    with tempfile.TemporaryDirectory() as tmp:
        ours = _mesh_fae_once(10, size, Path(tmp) / "fae.msh")
    result: dict[str, Any] = {
        "problem": f"default FAE (3 FAUs, coil, channels), tetra10, size {size} mm, "
        f"thin walls t/2, {mesh.WIRE_ELEMENTS} elements around the coil wire",
        "hxt": ours,
        "budget_s": 60.0,
        "within_budget": ours["total_s"] <= 60.0,
    }
    if peer:
        other = _mesh_fae_once(1, size, None)
        result["delaunay_peer"] = other
        result["mesh_time_ratio_delaunay_over_hxt"] = other["mesh_s"] / ours["mesh_s"]
    return result


def run_all(peer: bool = True) -> dict[str, Any]:
    """Every section: ``mesh`` here, ``molds`` from ``molds_benchmark`` in this module or,
    while it lives there, ``geometry.benchmark_molds.molds``."""
    report: dict[str, Any] = {"mesh": mesh_benchmark(peer=peer)}
    molds = globals().get("molds_benchmark")
    if not callable(molds):
        try:
            from geometry.benchmark_molds import molds
        except ImportError:
            molds = None
    if callable(molds):
        report["molds"] = molds()
    return report


def main(argv: list[str] | None = None) -> dict[str, Any]:
    """Run every section; print JSON with ``--json``."""
    parser = argparse.ArgumentParser(prog="python -m geometry.benchmark")
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--no-peer", action="store_true", help="skip the Delaunay peer run")
    args = parser.parse_args(argv)
    report = run_all(peer=not args.no_peer)
    text = json.dumps(report, indent=None if args.json else 2, default=float)
    print(text, file=sys.stdout)
    return report


if __name__ == "__main__":
    main()
