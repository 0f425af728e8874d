"""The complete mold set of a cast part, its checks, and its export (STL + PNG).

:func:`build_mold_set` turns a :class:`~geometry.mold.cast.CastModel` into every part a user
prints or casts (outer mold halves and base, wax cores, core mold halves) and checks them:

* every part watertight and manifold (manifold3d status and trimesh's watertightness and
  winding consistency of the exported mesh);
* volume identity: the poured region of the assembled mold (block minus mold parts, below
  the cast's top, minus the wax cores and the coil) against the profile's analytic silicone
  volume and against the boolean silicone solid (both within 1 %);
* printability of the printed parts: sampled minimum wall and overhang share (see
  :mod:`geometry.printability`); process warnings (pour temperatures vs mold materials).

Units: mm, mm^3, deg C.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from geometry.mold.build import (
    OuterMold,
    Part,
    build_core_mold,
    build_outer_mold,
    core_with_prints,
)
from geometry.mold.cast import CastModel
from geometry.mold.settings import MoldSettings
from geometry.mold.solids import box, to_trimesh, union_all
from geometry.printability import (
    overhang_report,
    process_warnings,
    wall_report,
)
from geometry.progress import Progress, quiet

#: Relative tolerance of the cast-volume identities (issue 3, item 8).
VOLUME_TOLERANCE = 0.01

#: A wax channel longer than this many diameters breaks easily when demolded.
SLENDER_WAX_LIMIT = 10.0


@dataclass
class VolumeCheck:
    """The poured silicone volume of the assembled mold against its two references."""

    cast_volume_mm3: float
    silicone_volume_mm3: float
    silicone_solid_volume_mm3: float
    seat_volume_mm3: float
    sprue_vent_volume_mm3: float
    key_gap_volume_mm3: float

    @property
    def error_vs_analytic(self) -> float:
        """Relative deviation of the cast from the analytic (Pappus) silicone volume."""
        return self.cast_volume_mm3 / self.silicone_volume_mm3 - 1.0

    @property
    def error_vs_solid(self) -> float:
        """Relative deviation of cast + coil-seat holes from the boolean silicone solid."""
        return (self.cast_volume_mm3 + self.seat_volume_mm3) / self.silicone_solid_volume_mm3 - 1.0

    def as_dict(self) -> dict:
        return {
            "cast_volume_mm3": self.cast_volume_mm3,
            "silicone_volume_mm3": self.silicone_volume_mm3,
            "silicone_solid_volume_mm3": self.silicone_solid_volume_mm3,
            "coil_seat_volume_mm3": self.seat_volume_mm3,
            "sprue_vent_volume_mm3": self.sprue_vent_volume_mm3,
            "relative_error_vs_analytic": self.error_vs_analytic,
            "relative_error_vs_solid": self.error_vs_solid,
            "relative_error_vs_analytic_with_seats": (
                (self.cast_volume_mm3 + self.seat_volume_mm3) / self.silicone_volume_mm3 - 1.0
            ),
            "within_tolerance": bool(
                abs(self.error_vs_analytic) <= VOLUME_TOLERANCE
                and abs(self.error_vs_solid) <= VOLUME_TOLERANCE
            ),
        }


@dataclass
class MoldSet:
    """Every part of a cast's mold set, its checks and warnings."""

    cast: CastModel
    parts: list[Part]
    outer: OuterMold
    volume: VolumeCheck
    warnings: list[str] = field(default_factory=list)
    parting_azimuth_deg: float = 0.0
    seconds: float = 0.0


def parting_azimuth_rad(cast: CastModel) -> float:
    """Azimuth of the outer mold's parting plane: as far as possible (mod 180 deg) from every
    off-axis channel, so the coil-seat ribs in that plane keep clear of the channels."""
    angles = []
    for core in cast.cores:
        for pr in core.prints:
            x, y = pr.exit_mm[0], pr.exit_mm[1]
            if np.hypot(x, y) > 1e-9:
                angles.append(np.arctan2(y, x))
    if not angles:
        return 0.0
    candidates = np.radians(np.arange(0.0, 180.0, 1.0))
    diff = np.abs(
        ((candidates[:, None] - np.asarray(angles)[None, :]) + np.pi / 2) % np.pi - np.pi / 2
    )
    return float(candidates[np.argmax(diff.min(axis=1))])


def cast_volume_check(cast: CastModel, outer: OuterMold, settings: MoldSettings) -> VolumeCheck:
    """Poured region of the assembled outer mold with the cores and the coil in place."""
    _z0, z1 = cast.z_range_mm
    mold = union_all([p.solid for p in outer.parts])
    (xl, yl, zl, xh, yh, _zh) = outer.box.bounding_box()
    void = outer.box - mold
    void = void ^ box((xl - 1, yl - 1, zl - 1), (xh + 1, yh + 1, z1))
    cores = union_all([core_with_prints(core, settings) for core in cast.cores])
    poured = void - cores - cast.coil_solid
    pieces = sorted(poured.decompose(), key=lambda s: s.volume(), reverse=True)
    cast_volume = pieces[0].volume() if pieces else 0.0
    return VolumeCheck(
        cast_volume_mm3=float(cast_volume),
        silicone_volume_mm3=float(cast.silicone_volume_mm3),
        silicone_solid_volume_mm3=float(cast.silicone_solid().volume()),
        seat_volume_mm3=float(outer.seats_in_cast.volume()),
        sprue_vent_volume_mm3=float(outer.sprue_and_vents.volume()),
        key_gap_volume_mm3=outer.key_gap_volume_mm3,
    )


def build_mold_set(cast: CastModel, settings: MoldSettings, quantity: int = 1) -> MoldSet:
    """All parts of the mold set of ``cast`` (``quantity`` casts needed), with checks."""
    start = time.perf_counter()
    settings.validate()
    turn = parting_azimuth_rad(cast)
    cast = cast.rotated(-turn)
    outer = build_outer_mold(cast, settings)
    parts = list(outer.parts)
    warnings = list(outer.warnings)
    lift = 0.8 * (cast.z_range_mm[1] - cast.z_range_mm[0]) + 10.0
    for core in cast.cores:
        parts.append(Part(core.name, core_with_prints(core, settings), "wax", explode=(0, 0, lift)))
        if core.channel_slenderness > SLENDER_WAX_LIMIT:
            warnings.append(
                f"{core.name}: its wax channel is {core.channel_slenderness:.0f} diameters long "
                f"({core.channel_diameter_mm:g} mm): fragile; a steel wire of that diameter "
                "through the core print's socket can form the channel instead"
            )
    for core in cast.cores:
        core_mold = build_core_mold(core, settings)
        parts.extend(core_mold.parts)
        warnings.extend(core_mold.slots_to_cut)
    for p in parts:
        p.quantity = quantity
    warnings.extend(
        process_warnings(
            settings.mold_material, settings.core_mold_material, settings.core_material
        )
    )
    volume = cast_volume_check(cast, outer, settings)
    if abs(volume.error_vs_analytic) > VOLUME_TOLERANCE:
        warnings.append(
            f"cast volume {volume.cast_volume_mm3:.0f} mm^3 deviates "
            f"{100 * volume.error_vs_analytic:+.2f} % from the analytic silicone volume"
        )
    return MoldSet(
        cast=cast,
        parts=parts,
        outer=outer,
        volume=volume,
        warnings=warnings,
        parting_azimuth_deg=float(np.degrees(turn)),
        seconds=time.perf_counter() - start,
    )


def part_report(
    part: Part,
    path: Path | None,
    settings: MoldSettings,
    prefix: str = "",
    printability: bool = True,
) -> dict:
    """Watertightness, volume and (printed parts, if ``printability``) walls and overhangs."""
    mesh = to_trimesh(part.solid)
    report = {
        "name": prefix + part.name,
        "path": str(path) if path is not None else None,
        "kind": part.kind,
        "quantity": part.quantity,
        "watertight": bool(
            mesh.is_watertight
            and mesh.is_winding_consistent
            and part.solid.status().name == "NoError"
        ),
        "volume_mm3": float(part.solid.volume()),
        "triangles": len(mesh.faces),
    }
    if printability and part.kind == "printed":
        report.update(wall_report(mesh.vertices, mesh.faces, settings.min_wall_mm, samples=400))
        report["overhang"] = overhang_report(mesh.vertices, mesh.faces, np.asarray(part.up))
    return report


def export_mold_set(
    mold_set: MoldSet,
    out_dir: Path,
    settings: MoldSettings,
    prefix: str = "",
    progress: Progress | None = None,
) -> list[dict]:
    """Write one binary STL per part into ``out_dir``; return the part reports.

    ``progress("mold export", k, parts, name)`` before part ``k`` and once at the end.
    """
    out_dir.mkdir(parents=True, exist_ok=True)
    report = progress or quiet
    reports = []
    n = len(mold_set.parts)
    for k, part in enumerate(mold_set.parts):
        report("mold export", k, n, part.name)
        path = out_dir / f"{prefix}{part.name}.stl"
        to_trimesh(part.solid).export(path, file_type="stl")
        reports.append(part_report(part, path, settings, prefix))
    report("mold export", n, n, "done")
    return reports


def render_exploded(mold_set: MoldSet, path: Path, window: tuple[int, int] = (1200, 900)) -> Path:
    """PNG of the exploded assembly (pyvista off-screen): halves apart, base down, cores up."""
    import pyvista as pv

    from geometry.preview import offscreen_plotter

    colors = {"printed": "#d9a441", "wax": "#c0392b", "steel": "#7f8c8d"}
    plotter = offscreen_plotter(window)
    shown = [p for p in mold_set.parts if "_mold_" not in p.name] + [
        p for p in mold_set.parts if p.name.endswith("_mold_a")
    ]
    side = 0.0
    for part in shown:
        mesh = to_trimesh(part.solid)
        offset = np.asarray(part.explode, dtype=float)
        if part.name.endswith("_mold_a"):
            # turned 180 deg about z, so the core's imprint on the parting face shows
            mesh.vertices[:, :2] *= -1.0
            side += 1.0
            (xl, _, _, xh, _, _) = mold_set.outer.box.bounding_box()
            offset = np.array([1.6 * (xh - xl) * side, 0.0, 0.0])
        faces = np.hstack([np.full((len(mesh.faces), 1), 3), mesh.faces]).ravel()
        poly = pv.PolyData(mesh.vertices + offset, faces)
        plotter.add_mesh(poly, color=colors[part.kind], smooth_shading=False, opacity=1.0)
    coil = to_trimesh(mold_set.cast.coil_solid)
    if len(coil.faces):
        faces = np.hstack([np.full((len(coil.faces), 1), 3), coil.faces]).ravel()
        plotter.add_mesh(pv.PolyData(coil.vertices, faces), color=colors["steel"])
    plotter.view_isometric()
    plotter.camera.zoom(1.1)
    path.parent.mkdir(parents=True, exist_ok=True)
    plotter.screenshot(str(path))
    plotter.close()
    return path
