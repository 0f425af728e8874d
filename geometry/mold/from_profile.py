"""Cast models of the FAU and the FAE built from the FAU profile and parameters.

The axisymmetric parts (envelope, cavities with the axial inlet, wire sections) come from
:mod:`geometry.profile`; the parts that are not axisymmetric are added here from the
parameters' documented meaning (:mod:`geometry.parameters`):

* the air channel of FAE layer ``j > 1``: a vertical bore of ``channel_diameter_mm`` at
  ``channel_radius_mm`` and angle ``channel_angles_deg[j - 2]``, from the base (z = 0) up into
  the floor of cavity ``j``;
* the *channel ribs*: where that bore crosses a lower layer's expansion zones, solid silicone
  replaces the cavity: a box of tangential width ``rib_width_mm`` from ``r_i - min_wall_mm``
  (``r_i`` the side wall's inner radius) outwards over the height of each expansion zone, as
  the same box as the CAD solids (:func:`geometry.profile.rib_box_mm`);
* the coil: a helix from the bottom of ``FAUParameters.coil_z_range_mm`` with
  ``coil_turns`` turns at ``coil_pitch_mm`` (phase 0 at +x).

Units: mm; the pour orientation is the part's own (z up, base at z = 0).
"""

from __future__ import annotations

import numpy as np

from geometry import profile
from geometry.mold.cast import CastModel, CoilHelix, CorePrint, CoreSpec, helix_tube
from geometry.mold.settings import MoldSettings
from geometry.mold.solids import (
    box,
    cylinder_between,
    drop_slivers,
    revolve_polygons,
    rotate_z,
    union_all,
)
from geometry.parameters import FAEParameters, FAUParameters


def _print_diameter_mm(channel_diameter_mm: float, settings: MoldSettings) -> float:
    """Core prints are thicker than the channel they continue, so the wax stub is sturdy."""
    return channel_diameter_mm + 2.0 * settings.min_wall_mm


def _rib_slabs(fae: FAEParameters, azimuth_rad: float, layer: int) -> object:
    """The channel ribs at ``azimuth_rad`` across both expansion zones of FAU ``layer``."""
    fau = fae.fau
    slabs = [
        box(*profile.rib_box_mm(fau, fae.rib_width_mm, lo, hi))
        for lo, hi in profile.fold_zone_z_mm(fau, layer)
    ]
    return rotate_z(union_all(slabs), azimuth_rad)


def _radius_at(polygon: np.ndarray, z: np.ndarray) -> np.ndarray:
    """Largest radius of a closed (r, z) polygon's boundary at each height ``z`` (0 if none)."""
    r0, z0 = polygon[:, 0][None, :], polygon[:, 1][None, :]
    r1, z1 = np.roll(r0, -1, axis=1), np.roll(z0, -1, axis=1)
    zz = np.asarray(z, dtype=float)[:, None]
    crosses = (z0 - zz) * (z1 - zz) <= 0.0
    with np.errstate(divide="ignore", invalid="ignore"):
        r = np.where(z0 == z1, np.maximum(r0, r1), r0 + (zz - z0) * (r1 - r0) / (z1 - z0))
    return np.where(crosses, r, 0.0).max(axis=1)


def rib_volume_mm3(fae: FAEParameters, layer: int, samples: int = 4000) -> float:
    """Volume of cavity ``layer`` that one channel rib fills (closed form per height).

    At height z the cavity is a disc of radius rho(z); the rib box ``r_in <= x``,
    ``|y| <= w / 2`` cuts from it the area ``int_{-y*}^{y*} (sqrt(rho^2 - y^2) - r_in) dy``,
    ``y* = min(w / 2, sqrt(rho^2 - r_in^2))``, whose antiderivative is elementary; the
    volume integrates that area over both expansion zones (midpoint rule, ``samples`` each).
    """
    fau = fae.fau
    polygon = profile.cavity_outline(fau, layer, include_inlet=True)
    r_in, half = fau.side_wall_inner_radius_mm - fau.min_wall_mm, fae.rib_width_mm / 2
    zb, tp, he, h = (
        (layer - 1) * fau.height_mm,
        fau.plate_thickness_mm,
        (fau.expansion_zone_height_mm),
        fau.height_mm,
    )
    dz = he / samples
    mid = dz * (np.arange(samples) + 0.5)
    z = np.concatenate([zb + tp + mid, zb + h - tp - he + mid])
    rho = _radius_at(polygon, z)
    rho = rho[rho > r_in]
    y = np.minimum(half, np.sqrt(rho**2 - r_in**2))
    area = y * np.sqrt(rho**2 - y**2) + rho**2 * np.arcsin(y / rho) - 2.0 * r_in * y
    return float(area.sum() * dz)


def fae_silicone_volume_mm3(fae: FAEParameters) -> float:
    """Analytic silicone volume of the FAE as built: the profile's axisymmetric Pappus volume
    minus the off-axis channel bores (pi d^2 / 4 from the base to each cavity floor) plus the
    channel ribs (:func:`rib_volume_mm3`)."""
    fau, n = fae.fau, fae.layers
    volume = profile.silicone_volume_mm3(fau, n)
    for j in range(2, n + 1):
        floor = (j - 1) * fau.height_mm + fau.plate_thickness_mm
        volume -= np.pi * fae.channel_diameter_mm**2 / 4.0 * floor
        volume += sum(rib_volume_mm3(fae, k) for k in range(1, j))
    return float(volume)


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
        z_lo = (layer - 1) * h
        # ribs of every channel that feeds a layer above this one
        above = [angles[j - 2] for j in range(layer + 1, n + 1)]
        slots = [blank ^ _rib_slabs(fae, a, layer) for a in above]
        solid = drop_slivers(blank - union_all(slots)) if slots else blank
        if layer == 1:
            # axial inlet: any meridian plane contains it; take the one perpendicular to the
            # first rib slot, so the slots pull straight out of the core mold
            azimuth = above[0] + np.pi / 2 if above else 0.0
            d_channel = fau.inlet_diameter_mm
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
        prints = (
            CorePrint(
                exit_point, (0.0, 0.0, -1.0), _print_diameter_mm(d_channel, settings), d_channel
            ),
        )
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
        silicone_volume_mm3=fae_silicone_volume_mm3(fae),
    )


def fau_cast(fau: FAUParameters, settings: MoldSettings) -> CastModel:
    """Cast model of one FAU (the FAE with a single layer)."""
    return fae_cast(FAEParameters(fau=fau, layers=1), settings, name="fau")
