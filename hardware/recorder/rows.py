"""Row types the recorder stores: one sample of every rig sensor, one event.

Units (the rig protocol's, see ``hardware/PROTOCOL.md``): pressures in kPa, distance in mm,
gyro rates in deg/s, accelerations in m/s^2, force sensors in raw counts plus the calibrated
force in N where a calibration exists, derived pose alpha/theta in degrees, length in mm;
``valve_bits`` and ``status_bits`` as the SAMPLE message carries them; ``point`` is the
index of the protocol plan point being executed (None outside a plan).
"""

from __future__ import annotations

from dataclasses import astuple, dataclass, fields

#: Event kinds the recorder knows (free text ``detail`` carries the specifics as JSON).
EVENT_KINDS = (
    "gap",  # missing device sequence numbers: seq_from..seq_to inclusive
    "fault",  # device FAULT message (code, channel)
    "reconnect",  # link lost and re-established
    "disconnect",  # link lost
    "nak",  # device refused a command
    "note",  # operator or engine note
    "point_start",  # protocol engine started plan point `point`
    "point_done",  # protocol engine completed plan point `point` (resume uses it)
    "resume",  # run resumed from a later process
    "vent",  # host vented the valves
)


@dataclass(frozen=True, slots=True)
class SampleRow:
    """One SAMPLE as recorded. ``host_time`` is Unix time in s; ``t_us`` the device clock."""

    host_time: float
    t_us: int
    seq: int
    p1_kpa: float
    p2_kpa: float
    p3_kpa: float
    distance_mm: float
    gyro_x_dps: float
    gyro_y_dps: float
    gyro_z_dps: float
    accel_x_ms2: float
    accel_y_ms2: float
    accel_z_ms2: float
    force1_raw: int
    force2_raw: int
    force3_raw: int
    valve_bits: int
    status_bits: int
    force1_n: float | None = None
    force2_n: float | None = None
    force3_n: float | None = None
    alpha_deg: float | None = None
    theta_deg: float | None = None
    length_mm: float | None = None
    point: int | None = None

    def values(self) -> tuple:
        """Field values in :data:`SAMPLE_COLUMNS` order."""
        return astuple(self)


#: Sample column names, in storage and CSV order (after ``run_id``).
SAMPLE_COLUMNS: tuple[str, ...] = tuple(f.name for f in fields(SampleRow))


@dataclass(frozen=True, slots=True)
class EventRow:
    """One event: ``kind`` from :data:`EVENT_KINDS`; ``detail`` a JSON-serialisable dict."""

    host_time: float
    kind: str
    detail: dict
    seq_from: int | None = None
    seq_to: int | None = None

    def __post_init__(self) -> None:
        if self.kind not in EVENT_KINDS:
            raise ValueError(f"event kind = {self.kind!r} is not allowed: one of {EVENT_KINDS}")
