"""FAU / FAE / robot solids with gmsh's OpenCASCADE kernel, tagged for the FEA.

Construction (all lengths mm, z up, FAE axis along z):

* the envelope (silicone + air) is the revolution of :func:`geometry.profile.envelope_outline`;
  each layer's air region the revolution of :func:`geometry.profile.cavity_outline`;
* the spring coil is a helical pipe (disc swept along an interpolating spline through points
  of the exact helix), one solid per FAU, physical volume ``coil`` (steel in the FEA);
* layer ``j > 1`` is fed by a vertical channel at ``channel_radius_mm``, angle
  ``channel_angles_deg[j-2]``, from the base up into its cavity floor; in every lower FAU's
  expansion zones a rib (a box) is cut out of the cavity where the channel passes, so the
  channel runs through silicone only
  (:func:`channel_clearances` measures that on the solids);
* all pieces are fragmented into one conformal model; the air volumes are then deleted, their
  faces stay as the cavity surfaces.

Physical groups (the contract with ``fea``): volumes ``silicone``, ``coil``, and for the robot
``platform_fixed``, ``platform_moving``; surfaces ``cavity_L{j}`` (FAU/FAE; layer 1 at the base)
or ``cavity_E{i}_L{j}`` (robot, FAE i in the paper's numbering), ``base`` (the fixed bottom
face), ``top`` (the top face / the moving platform's top face). A cavity group includes the
walls of its inlet bore / channel (they carry the same pressure); the opening at the base is
not part of any group.
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Iterator
from dataclasses import dataclass, field

import numpy as np

from geometry import profile
from geometry.parameters import FAEParameters, FAUParameters, RobotGeometryParameters

#: Points per coil turn on the interpolating helix spline (chord error < 0.1 % of radius).
HELIX_POINTS_PER_TURN = 16

#: gmsh's initialisation resets these signals to the C default, dropping Python's handlers
#: (a SIGTERM then killed ``pasoro fea run`` before it could write "stopped").
_GMSH_RESET_SIGNALS = ("SIGTERM",)


def _python_signal_handlers() -> dict:
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread():
        return {}
    return {name: signal.getsignal(getattr(signal, name)) for name in _GMSH_RESET_SIGNALS}


def _restore_signal_handlers(handlers: dict) -> None:
    import signal

    for name, handler in handlers.items():
        if callable(handler) or handler in (signal.SIG_IGN, signal.SIG_DFL):
            signal.signal(getattr(signal, name), handler)


@contextlib.contextmanager
def gmsh_session(threads: int = 2, name: str = "pasoro") -> Iterator[object]:
    """A quiet gmsh with a fresh current model ``name``; yields the ``gmsh`` module.

    The outermost session initialises gmsh and always finalises it, also when the body
    raises, so no model or option leaks into the next session. A nested session (gmsh
    already initialised by someone else) adds its own model, removes it on exit and makes
    the previous model current again; it never finalises the owner's gmsh. gmsh options are
    global: a nested session that changes mesh options changes them for the owner too.
    """
    import gmsh

    owner = not gmsh.isInitialized()
    if owner:
        handlers = _python_signal_handlers()
        gmsh.initialize(readConfigFiles=False, interruptible=False)
        _restore_signal_handlers(handlers)
    try:
        previous = None if owner else gmsh.model.getCurrent()
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.option.setNumber("General.NumThreads", threads)
        gmsh.model.add(name)
        try:
            yield gmsh
        finally:
            if not owner and gmsh.isInitialized():
                gmsh.model.remove()
                if previous:
                    gmsh.model.setCurrent(previous)
    finally:
        if owner and gmsh.isInitialized():
            gmsh.finalize()


@dataclass
class BuiltModel:
    """What a build left in the current gmsh model (tags valid until the session ends).

    Attributes:
        kind: ``"fau"``, ``"fae"`` or ``"robot"``.
        volumes: physical volume name -> OCC volume tags.
        surfaces: physical surface name -> OCC surface tags.
        fold_zones: boxes ``(xmin, ymin, zmin, xmax, ymax, zmax)`` of the thin expansion zones
            (for mesh-size control), mm.
        wire_diameter_mm, thin_wall_mm: smallest features, for mesh-size control.
        z_bottom_mm, z_top_mm: extent along z.
        channel_clearance: measured overlaps (mm^3) of channels with foreign cavities/coils.
        cavity_volumes_mm3: CAD volume of each air region (cavity + inlet/channel), mm^3.
    """

    kind: str
    volumes: dict[str, list[int]] = field(default_factory=dict)
    surfaces: dict[str, list[int]] = field(default_factory=dict)
    fold_zones: list[tuple[float, ...]] = field(default_factory=list)
    wire_diameter_mm: float = 1.0
    thin_wall_mm: float = 1.0
    z_bottom_mm: float = 0.0
    z_top_mm: float = 0.0
    channel_clearance: dict[str, float] = field(default_factory=dict)
    cavity_volumes_mm3: dict[str, float] = field(default_factory=dict)


# -- primitives --------------------------------------------------------------------------


def revolve_polygon(polygon: np.ndarray, seam_rad: float = 0.0) -> int:
    """Revolve a closed (r, z) polygon 360 degrees about z, its seam at angle ``seam_rad``."""
    import gmsh

    occ = gmsh.model.occ
    pts = [occ.addPoint(float(r), 0.0, float(z)) for r, z in polygon]
    lines = [occ.addLine(pts[i], pts[(i + 1) % len(pts)]) for i in range(len(pts))]
    surface = occ.addPlaneSurface([occ.addCurveLoop(lines)])
    out = occ.revolve([(2, surface)], 0, 0, 0, 0, 0, 1, 2 * math.pi)
    vols = [t for d, t in out if d == 3]
    occ.remove([(2, surface)], recursive=True)
    if seam_rad:
        occ.rotate([(3, vols[0])], 0, 0, 0, 0, 0, 1, seam_rad)
    return vols[0]


def _seam_angle(fae: FAEParameters) -> float:
    """Angle (rad) in the middle of the widest gap between channels: booleans of the ribs
    with the revolution seam produced an inverted solid when a rib sat on the seam."""
    angles = sorted(a % 360.0 for a in fae.channel_angles_deg)
    if not angles:
        return 0.0
    gaps = [((angles[(i + 1) % len(angles)] - a) % 360.0 or 360.0, a) for i, a in
            enumerate(angles)]
    gap, start = max(gaps)
    return math.radians(start + gap / 2)


def _coil(fau: FAUParameters, z_base: float) -> int:
    """Helical wire of one FAU as a solid: a disc swept along the helix (Frenet frame)."""
    import gmsh

    occ = gmsh.model.occ
    rc, pitch = fau.coil_diameter_mm / 2, fau.coil_pitch_mm
    z0, _ = fau.coil_z_range_mm
    turns = fau.coil_turns
    n = max(math.ceil(turns * HELIX_POINTS_PER_TURN), 8)
    theta = np.linspace(0.0, 2 * math.pi * turns, n + 1)
    pts = [
        occ.addPoint(rc * math.cos(t), rc * math.sin(t), z_base + z0 + pitch * t / (2 * math.pi))
        for t in theta
    ]
    wire = occ.addWire([occ.addSpline(pts)])
    tangent = np.array([0.0, rc, pitch / (2 * math.pi)])
    tangent /= np.linalg.norm(tangent)
    disk = occ.addDisk(rc, 0.0, z_base + z0, fau.wire_diameter_mm / 2, fau.wire_diameter_mm / 2,
                       zAxis=tangent.tolist(), xAxis=[1.0, 0.0, 0.0])
    out = occ.addPipe([(2, disk)], wire, "Frenet")
    occ.remove([(2, disk)], recursive=True)
    occ.remove([(1, wire)], recursive=True)
    return next(t for d, t in out if d == 3)


def _rib(fau: FAUParameters, width_mm: float, angle_rad: float, z0: float, z1: float) -> int:
    """The channel rib :func:`geometry.profile.rib_box_mm` at ``angle_rad`` over one
    expansion zone: cut from the lower cavity's air, it becomes a solid silicone rib that
    carries a channel. The outer shape is unchanged (the rib is never fused into the
    envelope: a rib face on the outer cylinder broke gmsh's meshing of that face)."""
    import gmsh

    occ = gmsh.model.occ
    (x0, y0, zlo), (x1, y1, zhi) = profile.rib_box_mm(fau, width_mm, z0, z1)
    tag = occ.addBox(x0, y0, zlo, x1 - x0, y1 - y0, zhi - zlo)
    occ.rotate([(3, tag)], 0, 0, 0, 0, 0, 1, angle_rad)
    return tag


def _channel(fae: FAEParameters, layer: int, z_start: float) -> int:
    """Vertical air channel of ``layer`` (>= 2) from ``z_start`` into its cavity floor."""
    import gmsh

    fau = fae.fau
    a = math.radians(fae.channel_angles_deg[layer - 2])
    r = fae.channel_radius_mm
    z_floor = (layer - 1) * fau.height_mm + fau.plate_thickness_mm
    # end 0.5 mm inside the cavity so the union is a clean overlap, not a touching face
    return gmsh.model.occ.addCylinder(
        r * math.cos(a), r * math.sin(a), z_start, 0, 0, z_floor + 0.5 - z_start,
        fae.channel_diameter_mm / 2,
    )


@dataclass
class _StackParts:
    envelope: int
    air: dict[int, int]
    coils: list[int]
    fold_zones: list[tuple[float, ...]]


def _stack(fae: FAEParameters, z_start: float = 0.0, ribs: bool = True) -> _StackParts:
    """Envelope, per-layer air (cavity + inlet/channel) and coils of one FAE at the origin."""
    import gmsh

    occ = gmsh.model.occ
    fau, n = fae.fau, fae.layers
    seam = _seam_angle(fae)
    envelope = revolve_polygon(profile.envelope_outline(fau, n), seam)
    air: dict[int, int] = {}
    rib_tags: dict[int, list[int]] = {k: [] for k in range(1, n + 1)}
    if ribs:
        for k in range(1, n):  # FAU k carries the channels of layers k+1..n
            for j in range(k + 1, n + 1):
                a = math.radians(fae.channel_angles_deg[j - 2])
                for z0, z1 in profile.fold_zone_z_mm(fau, k):
                    rib_tags[k].append(_rib(fau, fae.rib_width_mm, a, z0, z1))
    for k in range(1, n + 1):
        cav = revolve_polygon(profile.cavity_outline(fau, k, include_inlet=(k == 1)), seam)
        if k == 1 and z_start < 0:
            rin = fau.inlet_diameter_mm / 2
            bore = occ.addCylinder(0, 0, z_start, 0, 0, -z_start + 0.5, rin)
            out, _ = occ.fuse([(3, cav)], [(3, bore)])
            cav = out[0][1]
        if rib_tags[k]:
            out, _ = occ.cut([(3, cav)], [(3, t) for t in rib_tags[k]], removeTool=True)
            cav = out[0][1]
        if k > 1:
            out, _ = occ.fuse([(3, cav)], [(3, _channel(fae, k, z_start))])
            cav = out[0][1]
        air[k] = cav
    coils = [_coil(fau, (k - 1) * fau.height_mm) for k in range(1, n + 1)]
    R = fau.outer_radius_mm + 0.5
    zones = [
        (-R, -R, z0, R, R, z1)
        for k in range(1, n + 1)
        for z0, z1 in profile.fold_zone_z_mm(fau, k)
    ]
    return _StackParts(envelope, air, coils, zones)


def _place(parts: _StackParts, angle_rad: float, x: float, y: float) -> _StackParts:
    """Rotate a stack about z by ``angle_rad`` and move its axis to (x, y)."""
    import gmsh

    occ = gmsh.model.occ
    tags = [(3, parts.envelope)] + [(3, t) for t in parts.air.values()]
    tags += [(3, t) for t in parts.coils]
    occ.rotate(tags, 0, 0, 0, 0, 0, 1, angle_rad)
    occ.translate(tags, x, y, 0)
    zones = [(b[0] + x, b[1] + y, b[2], b[3] + x, b[4] + y, b[5]) for b in parts.fold_zones]
    return _StackParts(parts.envelope, parts.air, parts.coils, zones)


# -- assembly and tagging ----------------------------------------------------------------


def _assemble(
    kind: str,
    solids: dict[str, list[int]],
    air: dict[str, int],
    z_bottom: float,
    z_top: float,
) -> BuiltModel:
    """Fragment everything into one conformal model, classify pieces, tag, delete the air.

    ``solids`` maps a volume class (``silicone``, ``coil``, ``platform_*``) to input tags;
    ``air`` maps a cavity key (``L1``, ``E1_L2`` ...) to its air volume. Precedence of a
    fragment piece: air > coil > platform > silicone.
    """
    import gmsh

    occ = gmsh.model.occ
    labels: list[str] = []
    objects: list[tuple[int, int]] = []
    for cls in ("silicone", "platform_fixed", "platform_moving"):
        for t in solids.get(cls, []):
            objects.append((3, t))
            labels.append(cls)
    tools: list[tuple[int, int]] = []
    for key, t in air.items():
        tools.append((3, t))
        labels.append("air:" + key)
    for t in solids.get("coil", []):
        tools.append((3, t))
        labels.append("coil")
    _, out_map = occ.fragment(objects, tools)
    occ.synchronize()
    piece_labels: dict[int, set[str]] = {}
    for label, pieces in zip(labels, out_map, strict=True):
        for d, t in pieces:
            if d == 3:
                piece_labels.setdefault(t, set()).add(label)

    def classify(ls: set[str]) -> str:
        airs = sorted(x for x in ls if x.startswith("air:"))
        if airs:
            return airs[0]
        for cls in ("coil", "platform_fixed", "platform_moving"):
            if cls in ls:
                return cls
        return "silicone"

    piece_class = {t: classify(ls) for t, ls in piece_labels.items()}
    built = BuiltModel(kind=kind, z_bottom_mm=z_bottom, z_top_mm=z_top)
    for t, cls in sorted(piece_class.items()):
        if not cls.startswith("air:"):
            built.volumes.setdefault(cls, []).append(t)
    tol = 1e-6 * max(1.0, z_top - z_bottom)
    surfaces: dict[str, list[int]] = {}
    for _, s in gmsh.model.getEntities(2):
        up, _ = gmsh.model.getAdjacencies(2, s)
        classes = {piece_class.get(int(v), "silicone") for v in up}
        airs = {c for c in classes if c.startswith("air:")}
        solid = classes - airs
        if not solid:
            continue
        if airs and len(up) == 2:
            surfaces.setdefault("cavity_" + airs.pop()[4:], []).append(s)
            continue
        if len(up) != 1:
            continue  # an interface between two solids (e.g. coil/silicone)
        _, _, zmin, _, _, zmax = gmsh.model.getBoundingBox(2, s)
        if zmax < z_bottom + tol:
            surfaces.setdefault("base", []).append(s)
        elif zmin > z_top - tol:
            surfaces.setdefault("top", []).append(s)
    built.surfaces = dict(sorted(surfaces.items()))
    air_pieces = [(3, t) for t, cls in piece_class.items() if cls.startswith("air:")]
    occ.remove(air_pieces, recursive=False)
    occ.synchronize()
    for name, tags in built.volumes.items():
        gmsh.model.addPhysicalGroup(3, tags, name=name)
    for name, tags in built.surfaces.items():
        gmsh.model.addPhysicalGroup(2, tags, name=name)
    return built


def _annotate(
    built: BuiltModel,
    fau: FAUParameters,
    zones: list[tuple[float, ...]],
    clearance: dict[str, float],
    air_volumes: dict[str, float],
) -> BuiltModel:
    """Attach what meshing and reporting need to a freshly assembled model."""
    built.fold_zones = zones
    built.wire_diameter_mm = fau.wire_diameter_mm
    built.thin_wall_mm = fau.expansion_wall_thickness_mm
    built.channel_clearance = clearance
    built.cavity_volumes_mm3 = air_volumes
    return built


def build_fae_model(fae: FAEParameters, kind: str = "fae", coil: bool = True) -> BuiltModel:
    """Build an FAE (``kind="fau"`` for ``layers == 1``) in the current gmsh model.

    ``coil=False`` leaves the wire out (silicone only: the FEA variant embeds the coil).
    """
    parts = _stack(fae)
    clearance = channel_clearances_current(fae, parts)
    air_volumes = {f"L{k}": _volume(t) for k, t in parts.air.items()}
    if not coil:
        gmsh_remove(parts.coils)
    built = _assemble(
        kind,
        {"silicone": [parts.envelope], "coil": parts.coils if coil else []},
        {f"L{k}": t for k, t in parts.air.items()},
        0.0,
        fae.height_mm,
    )
    return _annotate(built, fae.fau, parts.fold_zones, clearance, air_volumes)


def build_fau_model(fau: FAUParameters) -> BuiltModel:
    """Build a single FAU (one layer, axial inlet) in the current gmsh model."""
    return build_fae_model(FAEParameters(fau=fau, layers=1), kind="fau")


def build_robot_model(
    params: RobotGeometryParameters, coil: bool = True, platforms: bool = True
) -> BuiltModel:
    """Build the robot: three FAEs on radius R between the fixed and the moving platform.

    ``coil=False, platforms=False`` is the FEA variant: silicone only, the FAEs standing on
    z = 0 (the inlets open there) up to the FAE height.
    """
    import gmsh

    occ = gmsh.model.occ
    fae, fau = params.fae, params.fae.fau
    tpl, H = params.platform_thickness_mm, fae.height_mm
    z0 = -tpl if platforms else 0.0
    rp = params.platform_diameter_mm / 2
    R = params.robot.radius_mm
    solids: dict[str, list[int]] = {"silicone": [], "coil": []}
    air: dict[str, int] = {}
    zones: list[tuple[float, ...]] = []
    clearance: dict[str, float] = {}
    air_volumes: dict[str, float] = {}
    for i, phi in sorted(params.fae_phase_angles_rad.items()):
        parts = _stack(fae, z_start=z0)
        if not coil:
            gmsh_remove(parts.coils)
            parts.coils = []
        for key, v in channel_clearances_current(fae, parts).items():
            clearance[f"E{i}_{key}"] = v
        parts = _place(parts, phi, R * math.cos(phi), R * math.sin(phi))
        solids["silicone"].append(parts.envelope)
        solids["coil"] += parts.coils
        air.update({f"E{i}_L{k}": t for k, t in parts.air.items()})
        air_volumes.update({f"E{i}_L{k}": _volume(t) for k, t in parts.air.items()})
        zones += parts.fold_zones
    if platforms:
        solids["platform_fixed"] = [occ.addCylinder(0, 0, -tpl, 0, 0, tpl, rp)]
        solids["platform_moving"] = [occ.addCylinder(0, 0, H, 0, 0, tpl, rp)]
    built = _assemble("robot", solids, air, z0, H + (tpl if platforms else 0.0))
    return _annotate(built, fau, zones, clearance, air_volumes)


def gmsh_remove(volumes: list[int]) -> None:
    """Delete OCC volumes (and their unshared boundaries) from the current model."""
    import gmsh

    if volumes:
        gmsh.model.occ.remove([(3, t) for t in volumes], recursive=True)


# -- channel routing check -----------------------------------------------------------------


def _volume(tag: int) -> float:
    import gmsh

    return float(gmsh.model.occ.getMass(3, tag))


def _overlap(a: int, b: int) -> float:
    """Volume of the intersection of two OCC volumes (both kept)."""
    import gmsh

    occ = gmsh.model.occ
    ca, cb = occ.copy([(3, a)]), occ.copy([(3, b)])
    out, _ = occ.intersect(ca, cb)
    vol = sum(_volume(t) for d, t in out if d == 3)
    if out:
        occ.remove(out, recursive=True)
    return vol


def channel_clearances_current(fae: FAEParameters, parts: _StackParts) -> dict[str, float]:
    """Overlap volumes (mm^3) of each channel with every foreign cavity and with the coils.

    A channel of layer ``j`` may only meet its own cavity; every returned value must be 0 for
    a valid routing (the ribs make it so). Keys: ``L{j}_in_L{k}``, ``L{j}_in_coil``.
    """
    import gmsh

    occ = gmsh.model.occ
    out: dict[str, float] = {}
    for j in range(2, fae.layers + 1):
        ch = _channel(fae, j, -1.0)
        for k, cav in parts.air.items():
            if k != j:
                out[f"L{j}_in_L{k}"] = _overlap(ch, cav)
        out[f"L{j}_in_coil"] = sum(_overlap(ch, c) for c in parts.coils)
        occ.remove([(3, ch)], recursive=True)
    return out


def channel_clearances(fae: FAEParameters, ribs: bool = True) -> dict[str, float]:
    """Build the FAE's pieces in a fresh gmsh session and measure channel overlaps (mm^3)."""
    with gmsh_session():
        parts = _stack(fae, ribs=ribs)
        return channel_clearances_current(fae, parts)


def require_clear_channels(clearance: dict[str, float], tol_mm3: float = 1e-6) -> None:
    """Raise ``RuntimeError`` naming every channel that crosses a cavity or a coil."""
    bad = {k: v for k, v in clearance.items() if v > tol_mm3}
    if bad:
        raise RuntimeError(
            "air channel crosses another cavity or a coil: "
            + ", ".join(f"{k} overlap {v:.3f} mm^3" for k, v in bad.items())
        )


def physical_volume_mm3(built: BuiltModel, name: str) -> float:
    """CAD volume of a physical volume group (sum of its OCC volumes), mm^3."""
    return sum(_volume(t) for t in built.volumes.get(name, []))


def physical_area_mm2(built: BuiltModel, name: str) -> float:
    """CAD area of a physical surface group, mm^2."""
    import gmsh

    return sum(float(gmsh.model.occ.getMass(2, t)) for t in built.surfaces.get(name, []))
