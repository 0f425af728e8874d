"""``pasoro geometry ...``: the edge of the ``geometry`` package (build, mold, bench).

Flags map onto the spec (:mod:`geometry.spec`): ``--size-mm`` overrides ``mesh.size_mm`` of
CONFIG, ``--clearance-mm`` overrides ``mold.clearance_mm``, and an error then names the flag.
Everything (the file, the flags, the estimated element count, the output directory) is
checked before any CAD work; progress goes to stderr through the one renderer, as a live bar
on a terminal and a plain line every few seconds otherwise.
"""

from __future__ import annotations

import argparse
from typing import Any

from geometry import benchmark, spec
from geometry.export import build_outputs
from geometry.mold import build_for, export_mold_set, render_exploded
from validation.cli import geometry_fea
from validation.edge import files
from validation.edge.errors import validate
from validation.edge.progress import ProgressRenderer


def _file_tables(config: str | None) -> dict[str, Any]:
    return {} if config is None else files.read_toml("CONFIG", config)


def _build(args: argparse.Namespace) -> dict[str, Any]:
    flags = validate(spec.BuildFlags, {"what": args.what, "png": not args.no_png},
                     aliases={"what": "--what"})
    data, aliases = spec.with_overrides(
        _file_tables(args.config),
        {"--size-mm": args.size_mm, "--thin-elements": args.thin_elements,
         "--wire-elements": args.wire_elements},
        spec.BUILD_OVERRIDES,
    )
    geometry = validate(spec.GeometrySpec, data, aliases=aliases, what=flags.what)
    out = files.output_dir("--out", args.out)
    params, settings = geometry.parameters(), geometry.mesh_settings()
    whats = ["fau", "fae", "robot"] if flags.what == "all" else [flags.what]
    results = {}
    with ProgressRenderer() as progress:
        for w in whats:
            target = out / w if len(whats) > 1 else out
            results[w] = build_outputs(params, w, target, settings, preview=flags.png,
                                       progress=progress)
    if len(whats) == 1:
        return results[whats[0]]
    first = results[whats[0]]
    return {
        "files": [f for r in results.values() for f in r["files"]],
        **{k: first[k] for k in ("silicone_volume_mm3", "cavity_volume_mm3",
                                 "bonding_area_mm2", "mesh")},
        "builds": results,
    }


def _mold(args: argparse.Namespace) -> dict[str, Any]:
    flags = validate(spec.MoldFlags, {"what": args.what, "png": not args.no_png},
                     aliases={"what": "--what"})
    data, aliases = spec.with_overrides(
        _file_tables(args.config),
        {flag: getattr(args, key.split(".")[1]) for flag, key in spec.MOLD_OVERRIDES.items()},
        spec.MOLD_OVERRIDES,
    )
    geometry = validate(spec.GeometrySpec, data, aliases=aliases)
    out = files.output_dir("--out", args.out)
    params, settings = geometry.parameters(), geometry.mold_settings()
    prefix = f"{flags.what}_"
    with ProgressRenderer() as progress:
        mold_set = build_for(params, flags.what, settings, progress=progress)
        parts = export_mold_set(mold_set, out, settings, prefix=prefix, progress=progress)
        files_out = [p["path"] for p in parts]
        if flags.png:
            progress("mold png", 0, 1, "exploded view")
            files_out.append(str(render_exploded(mold_set, out / f"{prefix}exploded.png")))
            progress("mold png", 1, 1, "exploded view")
    volume = mold_set.volume.as_dict()
    warnings = list(mold_set.warnings)
    for p in parts:
        if p["kind"] == "printed" and not p["min_wall_ok"]:
            warnings.append(
                f"{p['name']}: {100 * p['thin_area_share']:.1f} % of the surface is thinner "
                f"than {settings.min_wall_mm} mm"
            )
    ok = all(p["watertight"] for p in parts) and volume["within_tolerance"]
    result = {
        "what": flags.what,
        "files": files_out,
        "parts": parts,
        "part_count": len(parts),
        "parts_to_make": sum(p["quantity"] for p in parts),
        "cast_volume_mm3": volume["cast_volume_mm3"],
        "silicone_volume_mm3": volume["silicone_volume_mm3"],
        "volume_check": volume,
        "parting_azimuth_deg": mold_set.parting_azimuth_deg,
        "key_count": mold_set.outer.key_count,
        "coil_seat_count": mold_set.outer.seat_count,
        "vents": len(mold_set.outer.vents),
        "settings": {f: getattr(settings, f) for f in settings.__dataclass_fields__},
        "warnings": warnings,
        "build_seconds": mold_set.seconds,
    }
    if not ok:
        result["_exit_code"] = 1
    return result


def _bench(args: argparse.Namespace) -> dict[str, Any]:
    with ProgressRenderer() as progress:
        return benchmark.run_all(peer=not args.no_peer, progress=progress)


#: ``mold`` flags that override ``[mold]`` keys: (dest == key, type, help).
_MOLD_FLAGS = (
    ("clearance_mm", float, "FDM clearance of keys and sockets, mm (default 0.2)"),
    ("mold_margin_mm", float, "mold material around the cast, mm (default 8)"),
    ("mold_material", str, "outer mold material: PLA, PETG, ABS, ASA, silicone (default PLA)"),
    ("core_mold_material", str, "wax-core mold material (default PLA)"),
    ("core_material", str, "core material: casting_wax (pour 85 C), paraffin (pour 70 C)"),
)


def register(group: argparse._SubParsersAction, common: argparse.ArgumentParser) -> None:
    """Add ``build``, ``mold``, ``bench`` and ``fea-mesh`` (:mod:`validation.cli.geometry_fea`)
    to ``group`` (each with ``parents=[common]``)."""
    p = group.add_parser(
        "build",
        parents=[common],
        help="FAU / FAE / robot solids: STL, tetra10 + axisymmetric triangle6 meshes, PNG",
        description=(
            "Build the parametric solids (lengths in mm) from CONFIG.toml or the built-in "
            "defaults; write binary STL per solid, gmsh 4.1 .msh volume meshes with physical "
            "groups (silicone, coil, cavity_L*, base, top, ...) and a PNG preview. The "
            "tetra10 count is estimated first and refused beyond mesh.max_elements "
            "(default 10,000,000)."
        ),
    )
    p.add_argument("config", nargs="?", metavar="CONFIG.toml",
                   help="geometry TOML ([fau], [fae], [robot], [platform], [mesh], [mold]); "
                   "default built-in")
    p.add_argument("--out", required=True, metavar="DIR", help="output directory")
    p.add_argument("--what", default="fau",
                   help="fau | fae | robot | all (default fau; all = one sub-directory each)")
    p.add_argument("--size-mm", type=float, default=None, metavar="H",
                   help="global element size in mm, overrides mesh.size_mm (default 2.5, "
                   "allowed (0, 50] within the element limit)")
    p.add_argument("--thin-elements", type=int, default=None, metavar="N",
                   help="quadratic elements through the thin expansion wall, overrides "
                   "mesh.thin_elements (default 2)")
    p.add_argument("--wire-elements", type=int, default=None, metavar="N",
                   help="elements around the coil wire, overrides mesh.wire_elements "
                   "(default 12: meshed coil ~3.5 %% under the CAD volume; 5: -20 %%, 2.5x "
                   "fewer elements)")
    p.add_argument("--no-png", "--no-preview", dest="no_png", action="store_true",
                   help="skip the PNG preview (<what>.png), e.g. in batch use")
    p.set_defaults(handler=_build)

    m = group.add_parser(
        "mold",
        parents=[common],
        help="printable molds, wax cores and core molds (binary STL per part, PNG)",
        description=(
            "Outer mold (two halves split on a vertical parting plane + base, registration "
            "keys, sprue, vents, coil seats), wax cores with core prints, and a two-half mold "
            "per core. Lengths in mm, temperatures in deg C. Checks every part for "
            "watertightness, the cast volume against the silicone volume (1 %), walls and "
            "overhangs, and pour temperatures against mold materials."
        ),
    )
    m.add_argument("config", nargs="?", metavar="CONFIG.toml", help="geometry TOML (+ [mold])")
    m.add_argument("--out", required=True, metavar="DIR", help="output directory")
    m.add_argument("--what", default="fau", help="fau | fae | robot (default fau)")
    for name, kind, text in _MOLD_FLAGS:
        m.add_argument("--" + name.replace("_", "-"), dest=name, type=kind, default=None,
                       help=text + f", overrides mold.{name}")
    m.add_argument("--no-png", action="store_true", help="skip the exploded-assembly PNG")
    m.set_defaults(handler=_mold)

    b = group.add_parser(
        "bench",
        parents=[common],
        help="benchmark: default FAE tetra10 mesh (HXT vs gmsh Delaunay peer), molds; seconds",
        description="Time the default FAE tetra10 mesh (budget 60 s on 2 cores) against "
        "gmsh's Delaunay 3D algorithm in the same run, and the robot mold set (budget 30 s) "
        "against a gmsh/OCC peer; counts and seconds (docs/geometry.md has measured runs).",
    )
    b.add_argument("--no-peer", action="store_true", help="skip the Delaunay peer run")
    b.set_defaults(handler=_bench)
    geometry_fea.register(group, common)  # fea-mesh: validation/cli/geometry_fea.py


__all__ = ["register"]
