"""Pictures of shapes for the report (pyvista off-screen): deformed FEA results and molds.

Each function returns ``(path, None)`` or ``(None, reason)``, so a machine without an
off-screen GL context still gets its report, with the reason in the page.
"""

from __future__ import annotations

import contextlib
import os
import sys
from collections.abc import Iterator
from pathlib import Path


@contextlib.contextmanager
def muted_stderr() -> Iterator[None]:
    """File descriptor 2 to /dev/null for the block: VTK's C++ code prints "bad X server
    connection" on a headless host straight there, past any Python-level redirect."""
    sys.stderr.flush()
    saved = os.dup(2)
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, 2)
    os.close(devnull)
    try:
        yield
    finally:
        os.dup2(saved, 2)
        os.close(saved)


def section(vtu: Path, png: Path) -> Path:
    """An (r, z) result as the full section: deformed (coloured by von Mises stress, capped
    at its 95th percentile so the steel coil does not wash the silicone out) and mirrored
    about the axis, over the undeformed section in grey (matplotlib: no GL needed)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import meshio
    import numpy as np
    from matplotlib.tri import Triangulation

    m = meshio.read(str(vtu))
    tri = next(c.data for c in m.cells if c.type.startswith("triangle"))[:, :3]
    x, u = m.points[:, :2], m.point_data["displacement_mm"][:, :2]
    vm = np.asarray(m.point_data.get("von_mises_mpa", np.zeros(len(x))), dtype=float)
    cap = float(np.percentile(vm, 95)) or 1.0
    fig, ax = plt.subplots(figsize=(6.0, 7.0))
    try:
        for sign in (1.0, -1.0):
            ref = Triangulation(sign * x[:, 0], x[:, 1], tri)
            ax.triplot(ref, color="0.75", linewidth=0.2)
            cur = Triangulation(sign * (x[:, 0] + u[:, 0]), x[:, 1] + u[:, 1], tri)
            shade = ax.tripcolor(cur, np.minimum(vm, cap), shading="gouraud", cmap="viridis",
                                 vmin=0.0, vmax=cap)
        fig.colorbar(shade, ax=ax, label=f"von Mises stress (MPa), capped at {cap:.3g}")
        ax.set_aspect("equal")
        ax.set_xlabel("r (mm)")
        ax.set_ylabel("z (mm)")
        ax.set_title("deformed section (grey: undeformed)", fontsize=10)
        fig.tight_layout()
        png.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(png, dpi=110)
    finally:
        plt.close(fig)
    return png


def deformed(result_dir: Path | None, png: Path, dim: int) -> tuple[Path | None, str | None]:
    """The last step's deformed shape of an FEA result folder, colored by von Mises."""
    if result_dir is None:
        return None, "no result folder"
    vtus = sorted(result_dir.glob("step_*.vtu"))
    if not vtus:
        return None, f"no step_*.vtu in {result_dir}"
    if dim == 2:
        try:
            return section(vtus[-1], png), None
        except (OSError, KeyError, ValueError, StopIteration) as exc:
            return None, f"render failed: {type(exc).__name__}: {exc}"
    try:
        from fea.results import render_png

        png.parent.mkdir(parents=True, exist_ok=True)
        return render_png(vtus[-1], png, dim), None
    except Exception as exc:  # VTK without an off-screen context raises many kinds
        return None, f"render failed: {type(exc).__name__}: {exc}"


def mold_set(png: Path, what: str = "fae") -> tuple[Path | None, str | None, dict]:
    """The exploded mold set of the default geometry's ``what`` (geometry's mold builder)."""
    try:
        from geometry.mold import MoldSettings, build_for, render_exploded
        from geometry.parameters import DEFAULT_GEOMETRY

        molds = build_for(DEFAULT_GEOMETRY, what, MoldSettings())
        info = {"what": what, "parts": [p.name for p in molds.parts],
                "volume_check": molds.volume.as_dict(), "warnings": list(molds.warnings)}
        with muted_stderr():
            path = render_exploded(molds, png)
        return path, None, info
    except Exception as exc:
        return None, f"mold render failed: {type(exc).__name__}: {exc}", {}
