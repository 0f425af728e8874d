"""PNG previews rendered off-screen with pyvista: the one place geometry draws pictures.

Every PNG of ``geometry`` (the build preview, the molds' exploded view) goes through
:func:`offscreen_plotter`, which switches VTK to off-screen rendering and silences its logger:
without a display VTK prints an ANSI-coloured "bad X server connection" warning to stderr for
every picture, although the off-screen render works.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

#: Colour per physical volume group.
COLOURS = {
    "silicone": "#f2b880",
    "coil": "#5a5a6e",
    "platform_fixed": "#7fa7c9",
    "platform_moving": "#9fc7a9",
}


def render_preview(stl_parts: list[dict], path: str | Path, size_px: int = 900) -> str:
    """Render the STL parts (``[{"name", "path"}, ...]``) into one PNG; return its path.

    The silicone is drawn translucent so the embedded coil and the cavities show through.
    """
    import pyvista as pv

    plotter = offscreen_plotter((size_px, size_px))
    for part in stl_parts:
        surf = pv.read(part["path"])
        opacity = 0.35 if part["name"] == "silicone" else 1.0
        plotter.add_mesh(
            surf, color=COLOURS.get(part["name"], "#cccccc"), opacity=opacity,
            smooth_shading=False, label=part["name"],
        )
    # One text line per part: VTK's legend box clips its labels at this window size.
    for row, part in enumerate(stl_parts):
        plotter.add_text(
            part["name"], position=(12, size_px - 36 - 28 * row), font_size=14,
            color=COLOURS.get(part["name"], "#888888"),
        )
    plotter.view_isometric()
    plotter.camera.elevation = -10
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    plotter.screenshot(str(out))
    plotter.close()
    return str(out)


def offscreen_plotter(window_px: tuple[int, int]) -> Any:
    """A white off-screen ``pyvista.Plotter`` of ``window_px``, with VTK's warnings off."""
    import pyvista as pv
    from vtkmodules.vtkCommonCore import vtkLogger, vtkObject

    pv.OFF_SCREEN = True
    vtkLogger.SetStderrVerbosity(vtkLogger.VERBOSITY_OFF)
    vtkObject.GlobalWarningDisplayOff()
    plotter = pv.Plotter(off_screen=True, window_size=list(window_px))
    plotter.set_background("white")
    return plotter
