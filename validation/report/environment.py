"""What a reader needs to reproduce the report: versions, commands, case-file hashes."""

from __future__ import annotations

import platform
import sys
from importlib import metadata

DISTRIBUTIONS = ("pasoro", "numpy", "scipy", "scikit-fem", "gmsh", "meshio", "pyvista", "vtk",
                 "matplotlib", "pydantic", "manifold3d", "trimesh", "pypardiso", "pyserial")


def versions() -> dict[str, str]:
    """Installed versions of pasoro and the libraries its numbers depend on."""
    out = {"python": sys.version.split()[0], "platform": platform.platform()}
    for dist in DISTRIBUTIONS:
        try:
            out[dist] = metadata.version(dist)
        except metadata.PackageNotFoundError:
            out[dist] = "not installed"
    return out


def commands(argv: list[str], cases: list[dict]) -> list[str]:
    """The command that made this report, and one ``pasoro fea run`` per FEA case."""
    out = ["pasoro report " + " ".join(argv) if argv else "pasoro report --out report"]
    for c in cases:
        if c.get("case"):
            out.append(f"pasoro fea run {c['case']} --out {c['name']}-result --json")
    return out
