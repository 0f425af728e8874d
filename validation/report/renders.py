"""Pictures of shapes for the report (pyvista off-screen): deformed FEA results and molds.

Each function returns ``(path, None)`` or ``(None, reason)``, so a machine without an
off-screen GL context still gets its report, with the reason in the page.
"""

from __future__ import annotations

from pathlib import Path


def deformed(result_dir: Path | None, png: Path, dim: int) -> tuple[Path | None, str | None]:
    """The last step's deformed shape of an FEA result folder, colored by von Mises."""
    if result_dir is None:
        return None, "no result folder"
    vtus = sorted(result_dir.glob("step_*.vtu"))
    if not vtus:
        return None, f"no step_*.vtu in {result_dir}"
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
        return render_exploded(molds, png), None, info
    except Exception as exc:
        return None, f"mold render failed: {type(exc).__name__}: {exc}", {}
