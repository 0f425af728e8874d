"""Validated, immutable geometry parameters of the FAU, the FAE and the robot (all in mm).

The paper (section II.C, Fig. 4) describes the FAU only in words; its figures and prototype
dimensions are lost. The design chosen here (an assumption, documented in the README):

* a cylinder of outer diameter ``D`` and height ``h``; solid *plane connection plates* of
  thickness ``plate_thickness_mm`` at top and bottom (bonded over the whole disc to the
  neighbouring FAU, the paper's Fig. 2 argument);
* next to each plate a thin-walled *expansion zone* of height ``expansion_zone_height_mm``:
  the side wall there is a V-folded membrane (``fold_count`` folds of depth ``fold_depth_mm``,
  normal wall thickness ``expansion_wall_thickness_mm``); it unfolds when pressurized;
* between the two expansion zones a thick radial *side wall* (``side_wall_thickness_mm``) with
  an embedded helical spring coil (steel) that stops radial ballooning;
* an *air inlet* on the axis through the bottom plate.

An FAE stacks ``layers`` FAUs. Layer 1 is fed through the axial inlet; layer ``j > 1`` through
its own vertical channel at radius ``channel_radius_mm`` inside the thick side wall of the
layers below. Where the channel crosses a lower FAU's expansion zone, a solid *channel rib*
(width ``rib_width_mm``) bridges the fold, so the channel always runs through silicone and
never through another cavity (validated here and checked again on the built solid).

Validation happens in ``__post_init__``, before any CAD work: every impossible combination is
a :class:`ParameterError` (a ``ValueError``) naming the one field to change, its value and the
allowed range. The TOML tables that fill these dataclasses are :mod:`geometry.spec`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from model.kinematics import PHASES_RAD
from model.parameters import RobotParameters

#: Thinnest silicone wall that still fills reliably when poured (mm).
CASTABLE_MIN_WALL_MM = 1.0


#: Largest length any geometry parameter may take (mm): beyond it nothing is castable or
#: printable on a bench, and a typo such as 1e9 is refused by the key that carries it.
MAX_LENGTH_MM = 500.0


class ParameterError(ValueError):
    """A parameter outside its allowed range; names the core's own field.

    ``field`` is the dataclass field (``coil_diameter_mm``, ``platform_thickness_mm``),
    ``value`` the value given and ``reason`` what is allowed. The spec maps the field to the
    TOML key or flag the value came from.
    """

    def __init__(self, field: str, value: Any, reason: str) -> None:
        self.field, self.value, self.reason = field, value, reason
        super().__init__(f"{field} = {value!r} is not allowed: {reason}")


def _number(name: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise ParameterError(name, value, "must be a finite number")
    return float(value)


def _positive(name: str, value: Any, hi: float = MAX_LENGTH_MM) -> float:
    v = _number(name, value)
    if not 0 < v <= hi:
        raise ParameterError(name, value, f"must be in (0, {hi:g}] mm")
    return v


def _castable(name: str, value: Any, min_wall_mm: float) -> float:
    v = _positive(name, value)
    if v < min_wall_mm - 1e-12:
        raise ParameterError(
            name, value, f"a silicone wall must be >= {min_wall_mm} mm to be castable"
        )
    return v


def _integer(name: str, value: Any, lo: int, hi: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or not lo <= value <= hi:
        raise ParameterError(name, value, f"integer in [{lo}, {hi}]")
    return int(value)


def _need(condition: bool, name: str, value: Any, reason: str) -> None:
    if not condition:
        raise ParameterError(name, value, reason)


@dataclass(frozen=True)
class FAUParameters:
    """One flexible-actuated unit (FAU), paper section II.C / Fig. 4; all lengths in mm.

    Attributes:
        outer_diameter_mm: D, outer diameter of the cylinder.
        height_mm: h, height of one FAU (plate to plate, outer faces).
        plate_thickness_mm: thickness of each plane connection plate (top and bottom).
        side_wall_thickness_mm: radial thickness of the thick side wall carrying the coil.
        expansion_zone_height_mm: axial height of each thin-walled expansion zone.
        expansion_wall_thickness_mm: normal thickness of the folded expansion membrane.
        fold_count: number of V folds in each expansion zone.
        fold_depth_mm: radial depth of each fold (measured on the outer surface).
        wire_diameter_mm: diameter of the spring wire.
        coil_diameter_mm: mean diameter of the helical coil (wire centre line).
        coil_pitch_mm: axial advance of the coil per turn.
        inlet_diameter_mm: diameter of the axial air inlet through the bottom plate.
        min_wall_mm: thinnest castable silicone wall (default 1.0 mm).
    """

    outer_diameter_mm: float = 30.0
    height_mm: float = 25.0
    plate_thickness_mm: float = 2.5
    side_wall_thickness_mm: float = 6.0
    expansion_zone_height_mm: float = 5.0
    expansion_wall_thickness_mm: float = 1.07
    fold_count: int = 2
    fold_depth_mm: float = 0.94
    wire_diameter_mm: float = 1.0
    coil_diameter_mm: float = 26.5
    coil_pitch_mm: float = 2.0
    inlet_diameter_mm: float = 2.0
    min_wall_mm: float = CASTABLE_MIN_WALL_MM

    def __post_init__(self) -> None:
        m = _positive("min_wall_mm", self.min_wall_mm)
        D = _positive("outer_diameter_mm", self.outer_diameter_mm)
        h = _positive("height_mm", self.height_mm)
        tp = _castable("plate_thickness_mm", self.plate_thickness_mm, m)
        ts = _castable("side_wall_thickness_mm", self.side_wall_thickness_mm, m)
        he = _positive("expansion_zone_height_mm", self.expansion_zone_height_mm)
        _castable("expansion_wall_thickness_mm", self.expansion_wall_thickness_mm, m)
        n = _integer("fold_count", self.fold_count, 1, 20)
        d = _positive("fold_depth_mm", self.fold_depth_mm)
        dw = _positive("wire_diameter_mm", self.wire_diameter_mm)
        dc = _positive("coil_diameter_mm", self.coil_diameter_mm)
        pc = _positive("coil_pitch_mm", self.coil_pitch_mm)
        di = _positive("inlet_diameter_mm", self.inlet_diameter_mm)
        R = D / 2
        _need(
            ts < R - m, "side_wall_thickness_mm", self.side_wall_thickness_mm,
            f"with outer_diameter_mm = {D:g} the wall must leave a cavity of radius >= "
            f"min_wall_mm = {m}; allowed side_wall_thickness_mm < {R - m:g}",
        )
        _need(
            h > 2 * tp + 2 * he, "height_mm", self.height_mm,
            f"no room for the thick side wall with plate_thickness_mm = {tp:g} and "
            f"expansion_zone_height_mm = {he:g}; allowed height_mm > "
            f"2*plate_thickness_mm + 2*expansion_zone_height_mm = {2 * tp + 2 * he:g}",
        )
        w = self.fold_wall_width_mm
        _need(
            w < ts, "expansion_wall_thickness_mm", self.expansion_wall_thickness_mm,
            f"with fold_depth_mm = {d:g}, fold_count = {n}, expansion_zone_height_mm = "
            f"{he:g} the folded membrane is {w:.3f} mm wide horizontally; allowed: narrower "
            f"than side_wall_thickness_mm = {ts:g} (use shallower or fewer folds or a "
            "thinner membrane)",
        )
        _need(
            d + w < R - m, "fold_depth_mm", self.fold_depth_mm,
            f"the folds would reach the axis; need fold_depth_mm + membrane width "
            f"({w:.3f}) < {R - m:g}",
        )
        # The wire must fit in the side wall with castable silicone on both sides; checked
        # before the coil diameter so a thick wire is blamed, not the coil it cannot fit.
        _need(
            dw <= ts - 2 * m, "wire_diameter_mm", self.wire_diameter_mm,
            f"the wire must fit in side_wall_thickness_mm = {ts:g} with min_wall_mm = {m:g} "
            f"of silicone on both sides; allowed wire_diameter_mm in (0, {ts - 2 * m:g}]",
        )
        rw, ri = dw / 2, R - ts
        lo, hi = 2 * (ri + m + rw), 2 * (R - m - rw)
        _need(
            lo <= dc <= hi, "coil_diameter_mm", self.coil_diameter_mm,
            f"with wire_diameter_mm = {dw:g} the coil must lie inside the side wall with >= "
            f"{m} mm silicone on both sides; allowed coil_diameter_mm in [{lo:g}, {hi:g}]",
        )
        _need(
            pc >= dw + m, "coil_pitch_mm", self.coil_pitch_mm,
            f"silicone between turns must be castable; need coil_pitch_mm >= "
            f"wire_diameter_mm + min_wall_mm = {dw + m:g}",
        )
        span = self.coil_span_mm
        _need(
            span >= pc, "coil_pitch_mm", self.coil_pitch_mm,
            f"the coil needs at least one turn in the thick wall, whose usable height is "
            f"{span:g} mm; allowed coil_pitch_mm <= {span:g} (or a taller side wall)",
        )
        _need(
            di / 2 <= ri - m, "inlet_diameter_mm", self.inlet_diameter_mm,
            f"must be <= {2 * (ri - m):g} (inside the cavity with a castable margin)",
        )

    # -- derived sizes (mm) -------------------------------------------------------------
    @property
    def outer_radius_mm(self) -> float:
        return self.outer_diameter_mm / 2

    @property
    def side_wall_inner_radius_mm(self) -> float:
        """Radius of the cavity inside the thick side wall."""
        return self.outer_radius_mm - self.side_wall_thickness_mm

    @property
    def fold_half_pitch_mm(self) -> float:
        """Axial length of one straight flank of the V folds."""
        return self.expansion_zone_height_mm / (2 * self.fold_count)

    @property
    def fold_wall_width_mm(self) -> float:
        """Horizontal width of the folded membrane, ``t / cos(phi)`` for flank angle phi."""
        phi = math.atan2(self.fold_depth_mm, self.fold_half_pitch_mm)
        return self.expansion_wall_thickness_mm / math.cos(phi)

    @property
    def pressurized_diameter_mm(self) -> float:
        """Diameter of the cavity's floor/ceiling, the area the pressure pushes the plates
        apart with: ``2 (R - membrane width)``. The model's statics (eqs. 10-26) use the
        FAE diameter D = ``outer_diameter_mm`` in ``pi P D^2 / 4``; this is smaller."""
        return 2 * (self.outer_radius_mm - self.fold_wall_width_mm)

    @property
    def side_wall_z_range_mm(self) -> tuple[float, float]:
        """Axial extent of the thick side wall (between the two expansion zones)."""
        z0 = self.plate_thickness_mm + self.expansion_zone_height_mm
        return z0, self.height_mm - z0

    @property
    def coil_z_range_mm(self) -> tuple[float, float]:
        """Axial extent of the coil's wire centre line, castable margin at both ends."""
        z0, z1 = self.side_wall_z_range_mm
        margin = self.wire_diameter_mm / 2 + self.min_wall_mm
        return z0 + margin, z1 - margin

    @property
    def coil_span_mm(self) -> float:
        z0, z1 = self.coil_z_range_mm
        return z1 - z0

    @property
    def coil_turns(self) -> float:
        """Number of coil turns (may be fractional): span / pitch."""
        return self.coil_span_mm / self.coil_pitch_mm


@dataclass(frozen=True)
class FAEParameters:
    """A flexible-actuated element: ``layers`` FAUs stacked with plane connections.

    Attributes:
        fau: the FAU repeated in every layer.
        layers: number of FAUs (each independently pressurized).
        channel_diameter_mm: diameter of each upper layer's air channel.
        channel_radius_mm: radial position of the channels in the thick side wall; ``None``
            = midway in the allowed band between cavity and coil.
        channel_angles_deg: angle of the channel of layer 2, 3, ... about the FAE axis;
            ``None`` = evenly spread over 360 degrees.
        rib_width_mm: tangential width of the solid rib carrying a channel through a
            lower FAU's expansion zone; ``None`` = channel diameter + 2 * min wall.
    """

    fau: FAUParameters = field(default_factory=FAUParameters)
    layers: int = 3
    channel_diameter_mm: float = 1.2
    channel_radius_mm: float | None = None
    channel_angles_deg: tuple[float, ...] | None = None
    rib_width_mm: float | None = None

    def __post_init__(self) -> None:
        f = self.fau
        _need(isinstance(f, FAUParameters), "fau", f, "must be FAUParameters")
        n = _integer("layers", self.layers, 1, 10)
        dch = _positive("channel_diameter_mm", self.channel_diameter_mm)
        m, R, ri = f.min_wall_mm, f.outer_radius_mm, f.side_wall_inner_radius_mm
        rc, rw = f.coil_diameter_mm / 2, f.wire_diameter_mm / 2
        # Allowed band for the channel centre: inside the side wall, between cavity and coil.
        lo, hi = ri + dch / 2 + m, rc - rw - m - dch / 2
        if self.channel_radius_mm is None:
            object.__setattr__(self, "channel_radius_mm", 0.5 * (lo + hi))
        rch = _positive("channel_radius_mm", self.channel_radius_mm)
        if n > 1:
            _need(
                lo <= rch + 1e-9 and rch <= hi + 1e-9, "channel_radius_mm", rch,
                f"with channel_diameter_mm = {dch:g} the channel would cross a cavity or the "
                f"coil; allowed channel_radius_mm in [{lo:g}, {hi:g}] (cavity wall at r = "
                f"{ri:g}, coil at r = {rc:g} mm, >= {m} mm silicone around the channel)",
            )
            _need(
                rch + dch / 2 <= R - f.fold_wall_width_mm, "channel_radius_mm", rch,
                f"the channel must open fully into the cavity floor; need channel_radius_mm + "
                f"channel_diameter_mm/2 <= {R - f.fold_wall_width_mm:g}",
            )
            # The outer fold valleys reach in to R - fold depth; the channel passing them
            # (inside its rib) needs castable silicone between it and that valley.
            valley = R - f.fold_depth_mm
            reach = rch + dch / 2 + m
            r_max = valley - dch / 2 - m
            other = f" or channel_radius_mm <= {r_max:g}" if r_max >= lo else ""
            _need(
                reach <= valley + 1e-9, "fold_depth_mm", f.fold_depth_mm,
                f"with channel_radius_mm = {rch:g}, channel_diameter_mm = {dch:g} and "
                f"outer_diameter_mm = {f.outer_diameter_mm:g}, need channel_radius_mm + "
                f"channel_diameter_mm/2 + min_wall_mm <= outer_radius_mm - fold_depth_mm "
                f"({reach:g} > {valley:g}) so castable silicone stays between the channel and "
                f"the outer fold valley; allowed fold_depth_mm <= {R - reach:g}{other}",
            )
        if self.rib_width_mm is None:
            object.__setattr__(self, "rib_width_mm", dch + 2 * m)
        wr = _positive("rib_width_mm", self.rib_width_mm)
        _need(
            wr >= dch + 2 * m - 1e-9, "rib_width_mm", self.rib_width_mm,
            f"the rib must keep >= {m} mm silicone around the channel; need rib_width_mm >= "
            f"{dch + 2 * m:g}",
        )
        if self.channel_angles_deg is None:
            angles = tuple(360.0 * k / max(n - 1, 1) for k in range(n - 1))
        else:
            try:
                angles = tuple(
                    _number("channel_angles_deg", a) for a in self.channel_angles_deg
                )
            except (TypeError, ParameterError):
                raise ParameterError(
                    "channel_angles_deg", self.channel_angles_deg,
                    "a list of finite numbers (degrees)",
                ) from None
        _need(
            len(angles) == n - 1, "channel_angles_deg", list(angles),
            f"need layers - 1 = {n - 1} angles (one per layer above the first)",
        )
        object.__setattr__(self, "channel_angles_deg", angles)
        # Neighbouring ribs in the same expansion zone must not merge (factor 2 margin).
        for i, a in enumerate(angles):
            for b in angles[i + 1 :]:
                gap = abs((a - b + 180.0) % 360.0 - 180.0)
                chord = 2 * ri * math.sin(math.radians(gap) / 2)
                _need(
                    chord >= 2 * wr, "channel_angles_deg", list(angles),
                    f"channels at {a:g} and {b:g} deg are too close (chord {chord:.2f} mm at "
                    f"the cavity wall); need >= 2 * rib_width_mm = {2 * wr:g} mm",
                )

    @property
    def height_mm(self) -> float:
        return self.layers * self.fau.height_mm


@dataclass(frozen=True)
class RobotGeometryParameters:
    """Three FAEs at 120 degrees on radius ``robot.radius_mm`` between two platforms.

    FAE ``i`` (paper numbering) sits at phase angle ``phi_i`` about z: FAE3 at 0, FAE2 at
    2*pi/3, FAE1 at 4*pi/3, matching eqs. (1)-(3) of the model.

    Attributes:
        fae: the FAE used three times.
        robot: the model's parameter object (radius R, rest length, D); must agree with
            ``fae`` (rest length = layers * FAU height, D = FAU outer diameter).
        platform_thickness_mm: thickness of the fixed and of the moving platform.
        platform_diameter_mm: platform diameter; ``None`` = 2 * (R + D/2 + 5 mm).
    """

    fae: FAEParameters = field(default_factory=FAEParameters)
    robot: RobotParameters = field(default_factory=RobotParameters)
    platform_thickness_mm: float = 5.0
    platform_diameter_mm: float | None = None

    def __post_init__(self) -> None:
        fau, rob = self.fae.fau, self.robot
        _need(isinstance(rob, RobotParameters), "robot", rob,
              "must be model.parameters.RobotParameters")
        _need(
            rob.faus_per_fae == self.fae.layers, "faus_per_fae", rob.faus_per_fae,
            f"must equal fae.layers = {self.fae.layers}",
        )
        _need(
            math.isclose(rob.fae_rest_length_mm, self.fae.height_mm, rel_tol=1e-9),
            "fae_rest_length_mm", rob.fae_rest_length_mm,
            f"must equal fae.layers * fau.height_mm = {self.fae.height_mm:g}",
        )
        _need(
            math.isclose(rob.fae_diameter_mm, fau.outer_diameter_mm, rel_tol=1e-9),
            "fae_diameter_mm", rob.fae_diameter_mm,
            f"must equal fau.outer_diameter_mm = {fau.outer_diameter_mm:g}",
        )
        _castable("platform_thickness_mm", self.platform_thickness_mm, fau.min_wall_mm)
        need = 2 * (rob.radius_mm + fau.outer_radius_mm)
        if self.platform_diameter_mm is None:
            object.__setattr__(self, "platform_diameter_mm", need + 10.0)
        pd = _positive("platform_diameter_mm", self.platform_diameter_mm, 4 * MAX_LENGTH_MM)
        _need(
            pd >= need, "platform_diameter_mm", self.platform_diameter_mm,
            f"the FAEs must stand on it; need >= 2*(radius_mm + outer_diameter_mm/2) = "
            f"{need:g}",
        )

    @property
    def fae_phase_angles_rad(self) -> dict[int, float]:
        """Azimuth of FAE i (paper numbering) about z (radians), as ``model`` places it.

        Eqs. (1)-(3) give L_i = L - R alpha cos(theta + phi_i) with phi = (240, 120, 0) deg
        (``model.kinematics.PHASES_RAD``): FAE i is shortest when the platform bends towards
        its own azimuth, so it stands at -phi_i: FAE 3 at 0, FAE 1 at 120, FAE 2 at 240 deg.
        """
        return {i: float(-PHASES_RAD[i - 1] % (2 * math.pi)) for i in (3, 2, 1)}


DEFAULT_GEOMETRY = RobotGeometryParameters()
