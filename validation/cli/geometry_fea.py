"""``pasoro geometry fea-mesh``: the FEA mesh of the FAU, the FAE or the robot.

Silicone only, the coil embedded as a curve (3D) or as points (axisymmetric), the platforms'
bonding faces tagged; a JSON sidecar beside the ``.msh`` (docs/fea-meshes.md). The flags are
the ``[part]`` table's keys (:class:`validation.parts.PartSpec`).
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

#: flag names of the spec's keys, for one-line errors
ALIASES = {
    "kind": "--kind",
    "analysis": "--analysis",
    "size_mm": "--size-mm",
    "thin_elements": "--thin-elements",
    "coil_segments_per_turn": "--coil-segments",
    "config": "CONFIG",
}


def _fea_mesh(args: argparse.Namespace) -> dict[str, Any]:
    from geometry.fea_mesh import build_fea_mesh
    from validation.edge import errors, files
    from validation.edge.progress import ProgressRenderer
    from validation.parts import PartSpec, part_parameters

    data = {"kind": args.kind, "analysis": args.analysis, "config": args.config}
    for key in ("size_mm", "thin_elements", "coil_segments_per_turn"):
        if getattr(args, key) is not None:
            data[key] = getattr(args, key)
    spec = errors.validate(PartSpec, data, aliases=ALIASES)
    if spec.config is not None:
        files.input_file("CONFIG", spec.config)
    out = files.output_file("--out", args.out, suffix=".msh")
    params = part_parameters(spec, Path.cwd())
    with ProgressRenderer(enabled=not args.quiet) as progress:
        report = build_fea_mesh(
            spec.kind, spec.analysis, params, out, size_mm=spec.size_mm,
            thin_elements=spec.thin_elements, segments_per_turn=spec.coil_segments_per_turn,
            progress=progress,
        )
    return report.as_dict()


def register(group: argparse._SubParsersAction, common: argparse.ArgumentParser) -> None:
    """Add ``fea-mesh`` to the ``geometry`` command group."""
    p = group.add_parser(
        "fea-mesh",
        parents=[common],
        help="FEA mesh: silicone only, coil embedded, bonding faces tagged (+ JSON sidecar)",
        description=(
            "Mesh the FAU, the FAE or the three-FAE robot for the FEA (lengths in mm): one "
            "volume group 'silicone', cavity_L*/cavity_E*_L*, base, top (robot: base_E*, "
            "top_E*), a 'coil' group along the wire centre lines (3D lines, axisymmetric "
            "points), and OUT.json with the parameters, counts and membrane resolution."
        ),
    )
    p.add_argument("config", nargs="?", metavar="CONFIG.toml",
                   help="geometry TOML ([fau], [fae], [robot], [platform]); default built-in")
    p.add_argument("--kind", required=True, choices=["fau", "fae", "robot"], help="the part")
    p.add_argument("--analysis", default="3d", choices=["3d", "axisymmetric"],
                   help="3d (tetra10) or axisymmetric (triangle6, x = r, y = z); default 3d")
    p.add_argument("--out", required=True, metavar="FILE.msh", help="mesh file to write")
    p.add_argument("--size-mm", type=float, default=None, metavar="H",
                   help="global element size in mm (default 3, allowed 0.2..20)")
    p.add_argument("--thin-elements", type=int, default=None, metavar="N",
                   help="quadratic elements through the fold membranes (default 2, 1..6)")
    p.add_argument("--coil-segments", dest="coil_segments_per_turn", type=int, default=None,
                   metavar="N", help="coil line segments per turn, 3D (default 36, 8..720)")
    p.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    p.set_defaults(handler=_fea_mesh)
