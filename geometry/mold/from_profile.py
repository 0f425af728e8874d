"""Cast models of the FAU and the FAE built from the solids helper's profile and parameters.

The axisymmetric parts (envelope, cavities with the axial inlet, wire sections) come from
:mod:`geometry.profile`; the parts that are not axisymmetric are added here from the
parameters' documented meaning (:mod:`geometry.parameters`):

* the air channel of FAE layer ``j > 1``: a vertical bore of ``channel_diameter_mm`` at
  ``channel_radius_mm`` and angle ``channel_angles_deg[j - 2]``, from the base (z = 0) up into
  the floor of cavity ``j``;
* the *channel ribs*: where that bore crosses a lower layer's expansion zone, solid silicone
  of tangential width ``rib_width_mm`` from ``channel_radius_mm - channel_diameter_mm / 2 -
  min_wall_mm`` outwards replaces the cavity (a radial slab, clipped to the cavity);
* the coil: a helix from the bottom of ``FAUParameters.coil_z_range_mm`` with
  ``coil_turns`` turns at ``coil_pitch_mm`` (phase 0 at +x).

Units: mm; the pour orientation is the part's own (z up, base at z = 0).
"""

from __future__ import annotations

import numpy as np

from geometry import profile
from geometry.mold.cast import CastModel, CoilHelix, CorePrint, CoreSpec, helix_tube
from geometry.mold.settings import MoldSettings
from geometry.mold.solids import box, cylinder_between, revolve_polygons, rotate_z, union_all
from geometry.parameters import FAEParameters, FAUParameters


def _print_diameter_mm(channel_diameter_mm: float, settings: MoldSettings) -> float:
    """Core prints are thicker than the channel they continue, so the wax stub is sturdy."""
    return channel_diameter_mm + 2.0 * settings.min_wall_mm


def _rib_slab(fae: FAEParameters, azimuth_rad: float, z_lo: float, z_hi: float) -> object:
    """Radial slab of a channel rib at ``azimuth_rad`` between heights ``z_lo``, ``z_hi``."""
    fau = fae.fau
    r_in = fae.channel_radius_mm - fae.channel_diameter_mm / 2 - fau.min_wall_mm
    half = fae.rib_width_mm / 2
    slab = box((r_in, -half, z_lo), (fau.outer_radius_mm + 1.0, half, z_hi))
    return rotate_z(slab, azimuth_rad)


def fae_cast(fae: FAEParameters, settings: MoldSettings, name: str = "fae") -> CastModel:
    """Cast model of an FAE of ``fae.layers`` FAUs cast in one piece (layer 1 at the base)."""
    fau, n, seg = fae.fau, fae.layers, settings.segments
    h = fau.height_mm
    envelope_polygon = profile.envelope_outline(fau, n)
    envelope = revolve_polygons([envelope_polygon], seg)
    angles = [np.radians(a) for a in fae.channel_angles_deg]
    rch, dch = fae.channel_radius_mm, fae.channel_diameter_mm
    cores: list[CoreSpec] = []
    for layer in range(1, n + 1):
        polygon = profile.cavity_outline(fau, layer, include_inlet=True)
        blank = revolve_polygons([polygon], seg)
        z_lo, z_hi = (layer - 1) * h, layer * h
        # ribs of every channel that feeds a layer above this one
        above = [angles[j - 2] for j in range(layer + 1, n + 1)]
        slots = [blank ^ _rib_slab(fae, a, z_lo, z_hi) for a in above]
        solid = blank - union_all(slots) if slots else blank
        if layer == 1:
            azimuth, d_channel = 0.0, fau.inlet_diameter_mm
            exit_point = (0.0, 0.0, 0.0)
            length = fau.plate_thickness_mm
        else:
            azimuth, d_channel = angles[layer - 2], dch
            floor = z_lo + fau.plate_thickness_mm
            x, y = rch * np.cos(azimuth), rch * np.sin(azimuth)
            rod = cylinder_between((x, y, 0.0), (x, y, floor + 0.5), dch / 2, 24)
            solid = solid + rod
            exit_point = (float(x), float(y), 0.0)
            length = floor
        prints = (CorePrint(exit_point, (0.0, 0.0, -1.0), _print_diameter_mm(d_channel, settings)),)
        cores.append(
            CoreSpec(
                name=f"core_L{layer}",
                solid=solid,
                blank=blank if layer == 1 else blank + rod,
                prints=prints,
                polygon_mm=polygon,
                parting_azimuth_rad=azimuth,
                slot_azimuths_rad=tuple(above),
                slot_solids=tuple(slots),
                channel_slenderness=length / d_channel,
                channel_diameter_mm=d_channel,
            )
        )
    z0, _ = fau.coil_z_range_mm
    coils = tuple(
        CoilHelix(
            fau.coil_diameter_mm / 2,
            fau.wire_diameter_mm,
            (layer - 1) * h + z0,
            fau.coil_pitch_mm,
            fau.coil_turns,
        )
        for layer in range(1, n + 1)
    )
    coil_solid = union_all([helix_tube(c) for c in coils])
    return CastModel(
        name=name,
        envelope=envelope,
        envelope_polygon_mm=envelope_polygon,
        cores=tuple(cores),
        coils=coils,
        coil_solid=coil_solid,
        silicone_volume_mm3=profile.silicone_volume_mm3(fau, n),
    )


def fau_cast(fau: FAUParameters, settings: MoldSettings) -> CastModel:
    """Cast model of one FAU (the FAE with a single layer)."""
    return fae_cast(FAEParameters(fau=fau, layers=1), settings, name="fau")
