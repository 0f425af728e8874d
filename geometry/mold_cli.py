"""``pasoro geometry mold``: the printable mold set (binary STL per part) and an exploded PNG.

Configuration: the geometry TOML (``[fau]``, ``[fae]``, ``[robot]``, ``[platform]``) plus an
optional ``[mold]`` table of :class:`geometry.mold.settings.MoldSettings` fields; command-line
flags override the file. Everything is validated before any boolean work.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any


def _read_config(path: str | None) -> tuple[Any, dict]:
    """Geometry parameters and the ``[mold]`` table of the CONFIG file (defaults without)."""
    from geometry.parameters import DEFAULT_GEOMETRY, parameters_from_dict, read_toml

    if path is None:
        return DEFAULT_GEOMETRY, {}
    data = read_toml(path)
    mold = data.pop("mold", {})
    if not isinstance(mold, dict):
        raise ValueError("[mold] is not allowed as a value: must be a table")
    return parameters_from_dict(data), dict(mold)


#: Command-line flags that override ``[mold]`` keys (flag destination == settings field).
_FLAGS = (
    ("clearance_mm", float, "FDM clearance of keys and sockets, mm (default 0.2)"),
    ("mold_margin_mm", float, "mold material around the cast, mm (default 8)"),
    ("mold_material", str, "outer mold material: PLA, PETG, ABS, ASA, silicone (default PLA)"),
    ("core_mold_material", str, "wax-core mold material (default PLA)"),
    ("core_material", str, "core material: casting_wax (pour 85 C), paraffin (pour 70 C)"),
)


def _flag(name: str) -> str:
    """The command-line flag of a settings field (``clearance_mm`` -> ``--clearance-mm``)."""
    return "--" + name.replace("_", "-")


def handle_mold(args: argparse.Namespace) -> dict:
    """Build, check and export the mold set; return the JSON report."""
    from geometry.mold import WHAT
    from geometry.mold.settings import MoldSettings

    if args.what not in WHAT:
        raise ValueError(f"--what = {args.what!r} is not allowed: one of {', '.join(WHAT)}")
    params, table = _read_config(args.config)
    overrides = {
        name: getattr(args, name) for name, _, _ in _FLAGS if getattr(args, name) is not None
    }
    # one validation of file + flags: errors name the flag where the value came from one
    settings = MoldSettings.from_mapping(
        {**table, **overrides}, labels={name: _flag(name) for name in overrides}
    )
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise ValueError(f"--out = {str(out)!r} is not allowed: exists and is not a directory")

    from geometry.export import Stages
    from geometry.mold import build_for, export_mold_set, render_exploded

    prefix = f"{args.what}_"
    # steps: build, then export + checks per part (known after the build), then the PNG
    with Stages(f"geometry mold {args.what}", 1 + (0 if args.no_png else 1), "build") as stage:
        mold_set = build_for(params, args.what, settings)
        stage.add(2 * len(mold_set.parts))
        stage("export")
        parts = export_mold_set(mold_set, out, settings, prefix=prefix, on_step=stage)
        files = [p["path"] for p in parts]
        if not args.no_png:
            stage.progress.update(stage.task, description="PNG")
            png = render_exploded(mold_set, out / f"{prefix}exploded.png")
            files.append(str(png))
            stage("done")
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
        "what": args.what,
        "files": files,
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


def register_mold(group: argparse._SubParsersAction, common: argparse.ArgumentParser) -> None:
    """Add the ``mold`` sub-command to ``group``."""
    p = group.add_parser(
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
    p.add_argument("config", nargs="?", metavar="CONFIG.toml", help="geometry TOML (+ [mold])")
    p.add_argument("--out", required=True, metavar="DIR", help="output directory")
    p.add_argument("--what", default="fau", help="fau | fae | robot (default fau)")
    for name, kind, text in _FLAGS:
        p.add_argument(_flag(name), dest=name, type=kind, default=None, help=text)
    p.add_argument("--no-png", action="store_true", help="skip the exploded-assembly PNG")
    p.set_defaults(handler=handle_mold)
