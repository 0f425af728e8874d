"""``pasoro geometry ...``: the command group owned by ``geometry``.

``build`` writes STL of every solid, the tagged volume meshes and a PNG preview; ``mold`` is
registered by :mod:`geometry.mold_cli` (molds helper). Handlers import heavy modules lazily
so ``pasoro --help`` stays fast.
"""

from __future__ import annotations

import argparse
from typing import Any


def _parameters(config: str | None) -> Any:
    from geometry.parameters import DEFAULT_GEOMETRY, load_config

    return DEFAULT_GEOMETRY if config is None else load_config(config)


def _build(args: argparse.Namespace) -> dict[str, Any]:
    from pathlib import Path

    from geometry.export import build_outputs
    from geometry.mesh import _check_size

    if args.size_mm is not None:
        _check_size(args.size_mm)
    if not 1 <= args.thin_elements <= 6:
        raise ValueError(
            f"--thin-elements = {args.thin_elements} is not allowed: integer in [1, 6]"
        )
    if not 3 <= args.wire_elements <= 24:
        raise ValueError(
            f"--wire-elements = {args.wire_elements} is not allowed: integer in [3, 24]"
        )
    params = _parameters(args.config)  # validates before any CAD work
    whats = ["fau", "fae", "robot"] if args.what == "all" else [args.what]
    out = Path(args.out)
    results = {}
    for w in whats:
        target = out / w if len(whats) > 1 else out
        results[w] = build_outputs(params, w, target, args.size_mm, args.thin_elements,
                                   preview=not args.no_preview,
                                   wire_elements=args.wire_elements)
    if len(whats) == 1:
        return results[whats[0]]
    first = results[whats[0]]
    return {
        "files": [f for r in results.values() for f in r["files"]],
        **{k: first[k] for k in ("silicone_volume_mm3", "cavity_volume_mm3",
                                 "bonding_area_mm2", "mesh")},
        "builds": results,
    }


def _bench(args: argparse.Namespace) -> dict[str, Any]:
    from geometry import benchmark

    return benchmark.run_all(peer=not args.no_peer)


def register(group: argparse._SubParsersAction, common: argparse.ArgumentParser) -> None:
    """Add this package's sub-commands to ``group`` (each with ``parents=[common]``)."""
    p = group.add_parser(
        "build",
        parents=[common],
        help="FAU / FAE / robot solids: STL, tetra10 + axisymmetric triangle6 meshes, PNG",
        description=(
            "Build the parametric solids (lengths in mm) from CONFIG.toml or the built-in "
            "defaults; write binary STL per solid, gmsh 4.1 .msh volume meshes with physical "
            "groups (silicone, coil, cavity_L*, base, top, ...) and a PNG preview."
        ),
    )
    p.add_argument("config", nargs="?", metavar="CONFIG.toml",
                   help="geometry TOML ([fau], [fae], [robot], [platform]); default built-in")
    p.add_argument("--out", required=True, metavar="DIR", help="output directory")
    p.add_argument("--what", choices=["fau", "fae", "robot", "all"], default="fau",
                   help="which solid to build (default fau; all = one sub-directory each)")
    p.add_argument("--size-mm", type=float, default=None, metavar="H",
                   help="global element size in mm (default 2.5, allowed 0.05..50)")
    p.add_argument("--thin-elements", type=int, default=2, metavar="N",
                   help="quadratic elements through the thin expansion wall (default 2)")
    p.add_argument("--wire-elements", type=int, default=12, metavar="N",
                   help="elements around the coil wire (default 12: meshed coil ~3.5 %% under "
                   "the CAD volume; 5: -20 %%, 2.5x fewer elements)")
    p.add_argument("--no-preview", action="store_true",
                   help="skip the PNG preview (<what>.png)")
    p.set_defaults(handler=_build)
    b = group.add_parser(
        "bench",
        parents=[common],
        help="benchmark: default FAE tetra10 mesh (HXT vs gmsh Delaunay peer), molds; seconds",
        description="Time the default FAE tetra10 mesh (budget 60 s on 2 cores) against "
        "gmsh's Delaunay 3D algorithm in the same run, and the molds section if present; "
        "counts and seconds.",
    )
    b.add_argument("--no-peer", action="store_true", help="skip the Delaunay peer run")
    b.set_defaults(handler=_bench)
    try:
        from geometry.mold_cli import register_mold
    except ImportError:  # the molds helper's module is optional
        return
    register_mold(group, common)
