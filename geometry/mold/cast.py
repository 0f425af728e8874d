"""What a mold is built around: a cast part in its pour orientation (z up), as solids.

A :class:`CastModel` is the mold builders' own, minimal view of a part (FAU or FAE): the outer
envelope (silicone plus cavities), one :class:`CoreSpec` per wax core (the cavity's positive
including its air channel, plus the core prints that continue the channel out of the part),
the spring coils, and the (r, z) polygons used to find the high points where air gets trapped.
It is built from the solids helper's profile by :mod:`geometry.mold.from_profile`, or in tests
from simple closed-form shapes. Units: mm.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import manifold3d as mf
import numpy as np


@dataclass(frozen=True)
class CorePrint:
    """A core print: the stub of wax that continues an air channel out of the cast.

    It starts at ``exit_mm`` on the cast's surface and runs along the unit vector
    ``direction`` into the mold, where a socket of the same shape locates the core; it joins
    the core through the channel's own bore (``channel_diameter_mm``), so nothing of the print
    reaches into the silicone.
    """

    exit_mm: tuple[float, float, float]
    direction: tuple[float, float, float]
    diameter_mm: float
    channel_diameter_mm: float


@dataclass(frozen=True)
class CoilHelix:
    """A helical spring coil: centre line ``(r cos(t + phase), r sin(t + phase), z_start +
    pitch t / 2 pi)``, ``t`` from 0 to ``2 pi turns``.
    """

    radius_mm: float
    wire_diameter_mm: float
    z_start_mm: float
    pitch_mm: float
    turns: float
    phase_rad: float = 0.0

    def crossings_z_mm(self, azimuth_rad: float) -> np.ndarray:
        """Heights where the wire centre line crosses the half-plane at ``azimuth_rad``."""
        t0 = (azimuth_rad - self.phase_rad) % (2.0 * np.pi)
        t = t0 + 2.0 * np.pi * np.arange(0, int(np.ceil(self.turns)) + 1)
        t = t[t <= 2.0 * np.pi * self.turns + 1e-12]
        return self.z_start_mm + self.pitch_mm * t / (2.0 * np.pi)

    def length_mm(self) -> float:
        """Centre-line length: turns * sqrt((2 pi r)^2 + pitch^2)."""
        return self.turns * float(np.hypot(2.0 * np.pi * self.radius_mm, self.pitch_mm))


@dataclass(frozen=True)
class CoreSpec:
    """One wax core: the cavity's positive with its channel, and how it is cast.

    ``solid`` is the part of the core inside the cast (the cavity plus its air channel);
    ``prints`` continue the channel out into the mold; ``slots`` are solids removed from the
    cavity's solid of revolution (e.g. ribs carrying another layer's channel) with their
    azimuths, which the core mold has to form or leave for cutting; ``blank`` is the core
    before the slots were cut; ``parting_azimuth_rad`` the meridian plane its core mold is
    split on (the plane containing its own channel).
    """

    name: str
    solid: mf.Manifold
    blank: mf.Manifold
    prints: tuple[CorePrint, ...]
    polygon_mm: np.ndarray
    parting_azimuth_rad: float = 0.0
    slot_azimuths_rad: tuple[float, ...] = ()
    slot_solids: tuple[mf.Manifold, ...] = ()
    channel_slenderness: float = 0.0
    channel_diameter_mm: float = 0.0


@dataclass(frozen=True)
class CastModel:
    """A cast part in pour orientation: envelope, wax cores, coils and reference volumes.

    ``silicone_volume_mm3`` is the analytic (Pappus) silicone volume of the part from the
    profile; ``silicone_solid`` the boolean silicone solid (envelope minus cores minus coils).
    """

    name: str
    envelope: mf.Manifold
    envelope_polygon_mm: np.ndarray
    cores: tuple[CoreSpec, ...]
    coils: tuple[CoilHelix, ...]
    coil_solid: mf.Manifold
    silicone_volume_mm3: float

    @property
    def radius_mm(self) -> float:
        """Largest radius of the envelope."""
        return float(np.max(self.envelope_polygon_mm[:, 0]))

    @property
    def z_range_mm(self) -> tuple[float, float]:
        """Lowest and highest point of the envelope."""
        z = self.envelope_polygon_mm[:, 1]
        return float(z.min()), float(z.max())

    def rotated(self, angle_rad: float) -> CastModel:
        """The same cast turned by ``angle_rad`` about its axis (z)."""
        deg = float(np.degrees(angle_rad))
        c, s = np.cos(angle_rad), np.sin(angle_rad)

        def turn(v: tuple[float, float, float]) -> tuple[float, float, float]:
            return (c * v[0] - s * v[1], s * v[0] + c * v[1], v[2])

        cores = tuple(
            replace(
                core,
                solid=core.solid.rotate((0.0, 0.0, deg)),
                blank=core.blank.rotate((0.0, 0.0, deg)),
                prints=tuple(
                    replace(p, exit_mm=turn(p.exit_mm), direction=turn(p.direction))
                    for p in core.prints
                ),
                parting_azimuth_rad=core.parting_azimuth_rad + angle_rad,
                slot_azimuths_rad=tuple(a + angle_rad for a in core.slot_azimuths_rad),
                slot_solids=tuple(x.rotate((0.0, 0.0, deg)) for x in core.slot_solids),
            )
            for core in self.cores
        )
        return replace(
            self,
            envelope=self.envelope.rotate((0.0, 0.0, deg)),
            cores=cores,
            coils=tuple(replace(k, phase_rad=k.phase_rad + angle_rad) for k in self.coils),
            coil_solid=self.coil_solid.rotate((0.0, 0.0, deg)),
        )

    def silicone_solid(self) -> mf.Manifold:
        """Envelope minus every core (inside the cast) minus the coils (boolean)."""
        solid = self.envelope
        for core in self.cores:
            solid = solid - core.solid
        return solid - self.coil_solid


def helix_tube(coil: CoilHelix, around: int = 16, steps_per_turn: int = 72) -> mf.Manifold:
    """Closed tube of round wire swept along the helix, capped flat at both ends.

    The cross-section is a regular ``around``-gon in the plane normal to the centre line
    (Frenet frame of the helix); ``steps_per_turn`` samples per turn along it.
    """
    r, p = coil.radius_mm, coil.pitch_mm
    rw = coil.wire_diameter_mm / 2.0
    n_steps = max(2, int(np.ceil(coil.turns * steps_per_turn)) + 1)
    t = np.linspace(0.0, 2.0 * np.pi * coil.turns, n_steps)
    c = p / (2.0 * np.pi)
    phi = t + coil.phase_rad
    center = np.column_stack([r * np.cos(phi), r * np.sin(phi), coil.z_start_mm + c * t])
    tangent = np.column_stack([-r * np.sin(phi), r * np.cos(phi), np.full_like(t, c)])
    tangent /= np.linalg.norm(tangent, axis=1)[:, None]
    normal = np.column_stack([-np.cos(phi), -np.sin(phi), np.zeros_like(t)])
    binormal = np.cross(tangent, normal)
    a = np.linspace(0.0, 2.0 * np.pi, around, endpoint=False)
    ring = (
        center[:, None, :]
        + rw * np.cos(a)[None, :, None] * normal[:, None, :]
        + rw * np.sin(a)[None, :, None] * binormal[:, None, :]
    )
    verts = ring.reshape(-1, 3)
    faces = []
    for i in range(n_steps - 1):
        for j in range(around):
            a0 = i * around + j
            a1 = i * around + (j + 1) % around
            b0, b1 = a0 + around, a1 + around
            faces += [[a0, b0, a1], [a1, b0, b1]]
    start_c = len(verts)
    end_c = start_c + 1
    verts = np.vstack([verts, center[0], center[-1]])
    last = (n_steps - 1) * around
    for j in range(around):
        faces.append([start_c, j, (j + 1) % around])
        faces.append([end_c, last + (j + 1) % around, last + j])
    faces = np.asarray(faces, dtype=np.uint32)
    solid = mf.Manifold(mf.Mesh(verts.astype(np.float32), faces))
    if solid.is_empty() or solid.volume() < 0:
        solid = mf.Manifold(mf.Mesh(verts.astype(np.float32), faces[:, ::-1].copy()))
    return solid
