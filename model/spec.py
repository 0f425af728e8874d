"""Specs of the ``pasoro model`` flag sets and of a law CSV: pydantic models, the one idiom.

This is the only place of ``model`` where the lab's units become the core's: kPa -> MPa and
degrees -> radians (the ``*_mpa`` / ``*_rad`` properties). A spec's field is named after its
flag (``radius_mm`` <-> ``--radius-mm``, see :func:`flag_aliases`), so a ``ValidationError``
becomes one line naming the flag at the edge (``validation.edge.errors.validate``). Rules that
span several fields (the law's pressure range, FAEs that would overlap, a bend too sharp for
its length, a target outside the workspace) need the robot built first; they are the specs'
``check_*`` methods, which raise ``ValueError`` naming the flags. Specs take dicts; they never
read files (the edge reads the CSV and passes its rows).

Every range is a :class:`model._checks.Interval`, shared with the core's own checks.
"""

from __future__ import annotations

import math
from typing import Annotated, Any, ClassVar

import numpy as np
from pydantic import BaseModel, BeforeValidator, ConfigDict, Field, field_validator

from model import chain, kinematics, law, statics, workspace
from model._checks import Interval
from model.benchmark import MAX_SIZE, MIN_SIZE
from model.parameters import (
    DEFAULT_PARAMETERS,
    KPA_PER_MPA,
    PressureLaw,
    RobotParameters,
    max_fae_diameter_mm,
)

#: Magnitude limits of the flags. Far beyond any robot of this kind, they keep every product
#: of the chains (R * alpha, dP * area, ...) well inside float range: no overflow, no inf.
LENGTH_MM = Interval(1e-3, 1e4, "mm")
THETA_DEG = Interval(-360.0, 360.0, "deg")  # theta is periodic; a turn either way is enough
ALPHA_DEG = Interval(0.0, 360.0, "deg", high_open=True)
INCREMENT_KPA = Interval(-1e4, 1e4, "kPa")
FORCE_N = Interval(-1e6, 1e6, "N")
MOMENT_NMM = Interval(-1e9, 1e9, "N*mm")
#: The statics' bending range (one definition, in the core) shown in the flag's unit.
FORCE_ALPHA_DEG = statics.ALPHA_RANGE_RAD.scaled(180.0 / math.pi, "deg")
LAW_DEGREES = (1, 6)

Triplet = tuple[float, float, float]


def flag_aliases(model: type[BaseModel]) -> dict[str, str]:
    """Field name -> flag (``radius_mm`` -> ``--radius-mm``) for the one-line errors."""
    return {name: "--" + name.replace("_", "-") for name in model.model_fields}


def _optional(interval: Interval):
    def check(value: Any) -> Any:
        return value if value is None else interval.scalar(float(value))
    return BeforeValidator(check)


def parse_triplet(text: Any, interval: Interval | None, example: str) -> Triplet:
    """``"a,b,c"`` -> three finite floats (groups 1, 2, 3), each inside ``interval``."""
    parts = [p.strip() for p in str(text).split(",")]
    try:
        values = [float(p) for p in parts]
    except ValueError:
        values = []
    if len(values) != 3 or not all(math.isfinite(v) for v in values):
        raise ValueError("need exactly 3 finite comma-separated numbers, one per group "
                         f"1,2,3 (e.g. {example})")
    if interval is not None and interval.outside(np.array(values)).any():
        raise ValueError(f"each must be in {interval.text()}")
    return (values[0], values[1], values[2])


def _triplet(interval: Interval | None, example: str, keep_text: bool = False):
    def check(text: Any) -> Any:
        if text is None:
            return None
        values = parse_triplet(text, interval, example)
        return str(text) if keep_text else values
    return BeforeValidator(check)


OptLength = Annotated[float | None, _optional(LENGTH_MM)]
OptTheta = Annotated[float | None, _optional(THETA_DEG)]
OptAlpha = Annotated[float | None, _optional(ALPHA_DEG)]


class _Flags(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class LawTable(_Flags):
    """Rows ``pressure_kpa, elongation_mm`` of a law CSV (FEA or rig data), header removed."""

    rows: list[tuple[float, float]]

    @field_validator("rows", mode="before")
    @classmethod
    def _numbers(cls, rows: Any) -> list[tuple[float, float]]:
        out = []
        for k, row in enumerate(rows, start=1):
            try:
                out.append((float(row[0]), float(row[1])))
            except (ValueError, IndexError, TypeError):
                raise ValueError(f"data row {k} = {list(row)!r}: need rows 'pressure_kpa,"
                                 "elongation_mm' of numbers") from None
        if not out:
            raise ValueError("no data rows")
        return out

    def fit(self, degree: int) -> law.LawFit:
        """The least-squares law of ``degree`` through the rows (:func:`model.law.fit_law`)."""
        data = np.array(self.rows)
        return law.fit_law(data[:, 0], data[:, 1], degree)


class RobotFlags(_Flags):
    """The robot flags a command shares: radius, rest length, diameter, a fitted law."""

    #: Whether the command has --diameter-mm (the overlap message names what the user can set).
    HAS_DIAMETER: ClassVar[bool] = False

    radius_mm: OptLength = None
    rest_length_mm: OptLength = None
    diameter_mm: OptLength = None
    law_degree: int | None = None
    law_csv: str | None = None  # the file's name, for messages
    law_table: LawTable | None = None

    @field_validator("law_degree")
    @classmethod
    def _degree(cls, value: int | None) -> int | None:
        if value is not None and not LAW_DEGREES[0] <= value <= LAW_DEGREES[1]:
            raise ValueError(f"integer in [{LAW_DEGREES[0]}, {LAW_DEGREES[1]}]")
        return value

    def pressure_law(self) -> PressureLaw:
        """The paper's law, or the fit to ``law_table``."""
        if self.law_degree is not None and self.law_table is None:
            raise ValueError(f"--law-degree = {self.law_degree} is not allowed without "
                             "--law-csv: the degree is that of the fit to --law-csv FILE")
        if self.law_table is None:
            return DEFAULT_PARAMETERS.law
        try:
            return self.law_table.fit(2 if self.law_degree is None else self.law_degree).law
        except ValueError as exc:
            raise ValueError(f"--law-csv = {self.law_csv!r}: {exc}") from exc

    def parameters(self) -> RobotParameters:
        """Robot parameters from the flags; cross-field rules named in the flags' terms."""
        d = DEFAULT_PARAMETERS
        fields = {
            "radius_mm": d.radius_mm if self.radius_mm is None else self.radius_mm,
            "fae_rest_length_mm": (d.fae_rest_length_mm if self.rest_length_mm is None
                                   else self.rest_length_mm),
            "fae_diameter_mm": d.fae_diameter_mm if self.diameter_mm is None else self.diameter_mm,
        }
        the_law = self.pressure_law()
        r, diameter = fields["radius_mm"], fields["fae_diameter_mm"]
        limit = max_fae_diameter_mm(r)
        if diameter >= limit:
            if self.HAS_DIAMETER:
                raise ValueError(
                    f"--radius-mm = {r:g} with --diameter-mm = {diameter:g} is not allowed: "
                    f"neighbouring FAEs would overlap; need --diameter-mm < sqrt(3) * "
                    f"--radius-mm = {limit:.4g} mm (or --radius-mm > "
                    f"{diameter / math.sqrt(3.0):.4g} mm)"
                )
            raise ValueError(
                f"--radius-mm = {r:g} is not allowed: neighbouring FAEs of the default diameter "
                f"D = {diameter:g} mm would overlap; need --radius-mm > D / sqrt(3) "
                f"= {diameter / math.sqrt(3.0):.4g} mm"
            )
        return RobotParameters(faus_per_fae=d.faus_per_fae, law=the_law, **fields)

    def radius(self) -> float:
        """--radius-mm alone (kinematics needs no other parameter)."""
        return DEFAULT_PARAMETERS.radius_mm if self.radius_mm is None else self.radius_mm


class AttitudeFlags(RobotFlags):
    """``model attitude``: FAE lengths -> attitude."""

    lengths_mm: Annotated[Triplet, _triplet(LENGTH_MM, "90,100,110")]


class LengthsFlags(RobotFlags):
    """``model lengths``: attitude -> FAE lengths, eqs. (1)-(3)."""

    theta_deg: Annotated[float, _optional(THETA_DEG)]
    alpha_deg: Annotated[float, _optional(ALPHA_DEG)]
    length_mm: Annotated[float, _optional(LENGTH_MM)]

    @property
    def theta_rad(self) -> float:
        return math.radians(self.theta_deg)

    @property
    def alpha_rad(self) -> float:
        return math.radians(self.alpha_deg)


class ForwardFlags(RobotFlags):
    """``model forward``: group pressures -> attitude and pose."""

    pressures_kpa: Annotated[Triplet, _triplet(None, "40,0,0")]

    @property
    def pressures_mpa(self) -> np.ndarray:
        return np.array(self.pressures_kpa) / KPA_PER_MPA

    def check_pressures(self, params: RobotParameters) -> None:
        """Each pressure inside the law's range (the law may come from --law-csv)."""
        law.check_pressures("--pressures-kpa", np.array(self.pressures_kpa), params.law)


class InverseFlags(RobotFlags):
    """``model inverse``: a target attitude, or a platform position, -> pressures."""

    theta_deg: OptTheta = None
    alpha_deg: OptAlpha = None
    length_mm: OptLength = None
    #: Kept as given, so a refusal quotes the user's text.
    position_mm: Annotated[str | None, _triplet(None, "20,0,140", keep_text=True)] = None

    def target(self) -> tuple[float, float, float] | np.ndarray:
        """(theta_rad, alpha_rad, length_mm), or the position (3,) in mm; one of them."""
        if self.position_mm is not None:
            if any(v is not None for v in (self.theta_deg, self.alpha_deg, self.length_mm)):
                raise ValueError("--position-mm is not allowed together with --theta-deg, "
                                 "--alpha-deg or --length-mm: give one target")
            return np.array(parse_triplet(self.position_mm, None, ""))
        missing = [f for f, v in (("--theta-deg", self.theta_deg),
                                  ("--alpha-deg", self.alpha_deg),
                                  ("--length-mm", self.length_mm)) if v is None]
        if missing:
            raise ValueError(f"{', '.join(missing)} missing: give --theta-deg, --alpha-deg and "
                             "--length-mm, or --position-mm X,Y,Z")
        return math.radians(self.theta_deg), math.radians(self.alpha_deg), self.length_mm

    def check_position(self, position: np.ndarray, params: RobotParameters) -> None:
        """The target position off the negative axis and inside the workspace's bounds."""
        text = self.position_mm
        if position[0] == position[1] == 0.0 and position[2] <= 0.0:
            raise ValueError(f"--position-mm = {text!r} is not allowed: on the axis the target "
                             "needs z > 0 mm (no arc of < 360 deg ends there)")
        max_distance, max_polar = workspace.reachable_bounds(params)
        distance = math.hypot(*position)  # hypot scales: no overflow at 1e308
        polar = math.atan2(math.hypot(position[0], position[1]), position[2])
        if distance > max_distance or polar > max_polar:
            raise ValueError(
                f"--position-mm = {text!r} is not allowed: outside the reachable workspace; "
                f"need distance from the base centre <= {max_distance:.6g} mm (the longest "
                f"central length the law gives) and angle from the z axis <= "
                f"{math.degrees(max_polar):.4g} deg (half the largest bend), so z > 0 (given: "
                f"{distance:.4g} mm, {math.degrees(polar):.4g} deg)"
            )


class ForceFlags(RobotFlags):
    """``model force``: statics, eqs. (20)-(26), at a fixed bend, in either direction."""

    HAS_DIAMETER: ClassVar[bool] = True

    theta_deg: Annotated[float, _optional(THETA_DEG)] = 0.0
    alpha_deg: Annotated[float, _optional(FORCE_ALPHA_DEG)]
    length_mm: OptLength = None
    increments_kpa: Annotated[Triplet | None, _triplet(INCREMENT_KPA, "10,10,0")] = None
    force_n: Annotated[float | None, _optional(FORCE_N)] = None
    moment_nmm: Annotated[float | None, _optional(MOMENT_NMM)] = None

    @property
    def theta_rad(self) -> float:
        return math.radians(self.theta_deg)

    @property
    def alpha_rad(self) -> float:
        return math.radians(self.alpha_deg)

    @property
    def increments_mpa(self) -> np.ndarray:
        return np.array(self.increments_kpa) / KPA_PER_MPA

    def direction(self) -> str:
        """``"increments"`` (-> load) or ``"load"`` (-> increments); exactly one given."""
        if self.increments_kpa is not None:
            if self.force_n is not None or self.moment_nmm is not None:
                raise ValueError("--increments-kpa is not allowed together with --force-n or "
                                 "--moment-nmm: give one direction")
            return "increments"
        if self.force_n is not None:
            return "load"
        raise ValueError("--increments-kpa or --force-n missing: give increments "
                         "(-> output force) or a required force (-> increments)")

    def length(self, params: RobotParameters) -> float:
        """--length-mm, long enough for eqs. (1)-(3); by default the one-/two-group length."""
        theta, alpha = self.theta_rad, self.alpha_rad
        if self.length_mm is None:
            return float(chain.length_at_lowest_pressure(theta, alpha, params))
        bound = float(kinematics.shortest_fae_shortening_mm(
            np.asarray(theta), np.asarray(alpha), params.radius_mm))
        if self.length_mm <= bound:
            raise ValueError(
                f"--length-mm = {self.length_mm:g} with --alpha-deg = {self.alpha_deg:g}, "
                f"--theta-deg = {self.theta_deg:g} and --radius-mm = {params.radius_mm:g} is "
                f"not allowed: the shortest FAE would have length <= 0 (eqs. (1)-(3)); need "
                f"--length-mm > {bound:.6g} mm (R * alpha * max_i cos(theta + phi_i))"
            )
        return self.length_mm


class WorkspaceFlags(RobotFlags):
    """``model workspace``: the pressure box sampled on a grid."""

    samples: int = Field(21)
    png: str | None = None

    @field_validator("samples", mode="before")
    @classmethod
    def _samples(cls, value: Any) -> int:
        try:
            return workspace.check_samples(value)
        except ValueError:
            raise ValueError(f"integer in [2, {workspace.MAX_SAMPLES_PER_GROUP}] (n^3 samples, "
                             f"at most {workspace.MAX_SAMPLES_PER_GROUP**3:,})") from None


class LawFlags(_Flags):
    """``model law``: evaluate, invert, or fit the pressure law."""

    pressure_kpa: Annotated[float | None, _optional(Interval(unit="kPa"))] = None
    elongation_mm: Annotated[float | None, _optional(Interval(unit="mm"))] = None
    csv: str | None = None  # the file's name; the edge reads it into a LawTable
    degree: int = 2

    @field_validator("degree")
    @classmethod
    def _degree(cls, value: int) -> int:
        if not LAW_DEGREES[0] <= value <= LAW_DEGREES[1]:
            raise ValueError(f"integer in [{LAW_DEGREES[0]}, {LAW_DEGREES[1]}]")
        return value

    def mode(self) -> str:
        """Which one of --pressure-kpa, --elongation-mm, --csv was given."""
        given = [f for f, v in (("--pressure-kpa", self.pressure_kpa),
                                ("--elongation-mm", self.elongation_mm), ("--csv", self.csv))
                 if v is not None]
        if len(given) != 1:
            raise ValueError(f"{' and '.join(given) or 'no option'} given: need exactly one of "
                             "--pressure-kpa, --elongation-mm, --csv")
        return given[0].removeprefix("--")

    @property
    def pressure_mpa(self) -> float:
        return self.pressure_kpa / KPA_PER_MPA


class BenchFlags(_Flags):
    """``model bench``: poses per vectorized run."""

    size: int = 1_000_000

    @field_validator("size")
    @classmethod
    def _size(cls, value: int) -> int:
        if not MIN_SIZE <= value <= MAX_SIZE:
            raise ValueError(f"integer in [{MIN_SIZE}, {MAX_SIZE}]")
        return value
