"""Simple closed-form casts for the mold tests: a plain tube with a through core."""

from __future__ import annotations

import manifold3d as mf
import numpy as np

from geometry.mold.cast import CastModel, CorePrint, CoreSpec
from geometry.mold.solids import revolve_polygons

TUBE_R, TUBE_r, TUBE_H = 10.0, 5.0, 20.0


def tube_cast(segments: int, print_diameter_mm: float = 4.0) -> CastModel:
    """Silicone tube (outer radius 10, bore 5, height 20 mm) around a wax core filling the bore.

    The core stands on a core print of ``print_diameter_mm`` through the base; no coil.
    """
    envelope_polygon = np.array([[0.0, 0.0], [TUBE_R, 0.0], [TUBE_R, TUBE_H], [0.0, TUBE_H]])
    core_polygon = np.array([[0.0, 0.0], [TUBE_r, 0.0], [TUBE_r, TUBE_H], [0.0, TUBE_H]])
    core = revolve_polygons([core_polygon], segments)
    spec = CoreSpec(
        name="core",
        solid=core,
        blank=core,
        prints=(CorePrint((0.0, 0.0, 0.0), (0.0, 0.0, -1.0), print_diameter_mm, 2 * TUBE_r),),
        polygon_mm=core_polygon,
    )
    return CastModel(
        name="tube",
        envelope=revolve_polygons([envelope_polygon], segments),
        envelope_polygon_mm=envelope_polygon,
        cores=(spec,),
        coils=(),
        coil_solid=mf.Manifold(),
        silicone_volume_mm3=float(np.pi * (TUBE_R**2 - TUBE_r**2) * TUBE_H),
    )
