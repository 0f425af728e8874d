"""Specs of the ``rig`` command line's flag sets: pydantic models, validated before any work.

Each model takes a dict of flag values (the edge, ``validation/cli/rig*.py``, maps argparse's
namespace onto it; a ``ValidationError`` becomes one line naming the flag there). Ranges come
from :mod:`hardware.limits`. Units are the rig's: kPa, s, Hz, mm. List flags arrive as text
(``--groups 1,2``, ``--group-sets "1;1,2"``) and are parsed here, so their errors name the
flag and the text given.
"""

from __future__ import annotations

import math
from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field, field_validator

from hardware import limits
from hardware.plans.plans import PROTOCOLS, PlanParameters

Kpa = Annotated[float, Field(allow_inf_nan=False)]
PositiveS = Annotated[float, Field(gt=0, allow_inf_nan=False)]


class _Spec(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


def _ints(text: str, what: str) -> tuple[int, ...]:
    parts = [p.strip() for p in text.split(",")]
    if not text.strip() or any(not p for p in parts):
        raise ValueError(f"{what}: comma-separated groups 1, 2, 3 with none empty")
    try:
        values = tuple(int(p) for p in parts)
    except ValueError:
        raise ValueError(f"{what}: comma-separated integers (groups 1, 2, 3)") from None
    if any(v not in (1, 2, 3) for v in values) or len(set(values)) != len(values):
        raise ValueError(f"{what}: distinct groups from 1, 2, 3")
    return values


def _floats(text: str) -> tuple[float, ...]:
    parts = [p.strip() for p in text.split(",")]
    if not text.strip() or any(not p for p in parts):
        raise ValueError("comma-separated numbers with none empty")
    try:
        values = tuple(float(p) for p in parts)
    except ValueError:
        raise ValueError("comma-separated numbers") from None
    if not all(math.isfinite(v) for v in values):
        raise ValueError("finite numbers")
    return values


class PortSpec(_Spec):
    """Exactly one of a pyserial URL and a port file."""

    port: str | None = None
    port_file: str | None = None

    def check(self) -> None:
        """Cross-flag rules (one-line ``ValueError`` naming the flags)."""
        if (self.port is None) == (self.port_file is None):
            raise ValueError(
                f"--port = {self.port}, --port-file = {self.port_file} is not allowed: give "
                "exactly one (a pyserial URL, or the file `pasoro rig simulate --port-file` "
                "writes)")
        if self.port is not None and not self.port.strip():
            raise ValueError("--port = '' is not allowed: a pyserial URL or device path")


class RunSpec(PortSpec):
    """``rig run``: a protocol's plan parameters, the run's options, or a resume."""

    protocol: Literal[PROTOCOLS] | None = None  # type: ignore[valid-type]
    db: str
    max_kpa: Annotated[float, Field(ge=limits.MIN_MAX_KPA, le=limits.CEILING_KPA,
                                    allow_inf_nan=False)] | None = None
    step_kpa: Annotated[float, Field(gt=0, allow_inf_nan=False)] = 5.0
    dwell_s: PositiveS = 2.0
    groups: str | None = None
    hold_kpa: str | None = None
    step_to_kpa: Kpa | None = None
    base_kpa: Kpa = 10.0
    base_group: int = 1
    group_sets: str | None = None
    fixture_s: PositiveS | None = None
    rate_hz: Annotated[int, Field(ge=1, le=limits.MAX_SAMPLE_RATE_HZ)] | None = None
    calibration: str | None = None
    note: str = ""
    resume: Annotated[int, Field(ge=1)] | None = None
    reconnect_attempts: Annotated[int, Field(ge=0, le=10_000)] = 50
    no_progress: bool = False

    @field_validator("groups")
    @classmethod
    def _groups(cls, v: str | None) -> str | None:
        if v is not None:
            _ints(v, "give groups")
        return v

    @field_validator("hold_kpa")
    @classmethod
    def _hold(cls, v: str | None) -> str | None:
        if v is not None:
            _floats(v)
        return v

    @field_validator("group_sets")
    @classmethod
    def _sets(cls, v: str | None) -> str | None:
        if v is not None:
            sets = v.split(";")
            if any(not s.strip() for s in sets):
                raise ValueError("sets of groups separated by ';' (e.g. '1;1,2;1,2,3'), "
                                 "none empty")
            for s in sets:
                _ints(s, f"set {s.strip()!r}")
        return v

    def check(self) -> None:
        super().check()
        if self.resume is None and self.protocol is None:
            raise ValueError(f"PROTOCOL = None is not allowed: give one of "
                             f"{', '.join(PROTOCOLS)} or --resume RUN_ID")

    def plan_parameters(self) -> PlanParameters:
        """The plan's parameters (defaults where a flag was not given)."""
        kw: dict = {
            "max_kpa": self.max_kpa if self.max_kpa is not None else limits.PLAN_MAX_KPA,
            "step_kpa": self.step_kpa, "dwell_s": self.dwell_s, "base_kpa": self.base_kpa,
            "base_group": self.base_group, "step_to_kpa": self.step_to_kpa,
            "fixture_s": self.fixture_s,
        }
        if self.groups is not None:
            kw["groups"] = _ints(self.groups, "groups")
        if self.hold_kpa is not None:
            kw["hold_kpa"] = _floats(self.hold_kpa)
        if self.group_sets is not None:
            kw["group_sets"] = tuple(_ints(s, "set") for s in self.group_sets.split(";"))
        return PlanParameters(**kw)


#: Plan-parameter field -> its flag, for core errors (``build_plan``) shown at the edge.
RUN_FLAGS = {
    "max_kpa": "--max-kpa", "step_kpa": "--step-kpa", "dwell_s": "--dwell-s",
    "groups": "--groups", "hold_kpa": "--hold-kpa", "step_to_kpa": "--step-to-kpa",
    "base_kpa": "--base-kpa", "base_group": "--base-group", "group_sets": "--group-sets",
    "fixture_s": "--fixture-s", "rate_hz": "--rate-hz", "resume": "--resume",
    "reconnect_attempts": "--reconnect-attempts", "protocol": "PROTOCOL", "db": "--db",
    "port": "--port", "port_file": "--port-file", "calibration": "--calibration",
}


class CalibrateSpec(PortSpec):
    """``rig calibrate``: rest recording and optional force fits."""

    seconds: Annotated[float, Field(ge=0.2, le=600, allow_inf_nan=False)] = 2.0
    straight_length_mm: Annotated[float, Field(ge=limits.MIN_LENGTH_MM,
                                               le=limits.MAX_LENGTH_MM,
                                               allow_inf_nan=False)] | None = None
    force_csv: str | None = None
    force_degree: Annotated[int, Field(ge=1, le=3)] = 2
    out: str
    no_progress: bool = False


class StatusSpec(PortSpec):
    """``rig status``: read the device's state; ``reset_fault`` clears a latched fault."""

    reset_fault: bool = False


class SimulateSpec(_Spec):
    """``rig simulate``: the simulated rig's firmware limits, faults and endpoints."""

    port_file: str | None = None
    tcp: Annotated[int, Field(ge=0, le=65535)] | None = None
    faults: str = ""
    seed: Annotated[int, Field(ge=0)] = 0
    rate_hz: Annotated[int, Field(ge=0, le=limits.MAX_SAMPLE_RATE_HZ)] = \
        limits.BOOT_SAMPLE_RATE_HZ
    max_kpa: Annotated[float, Field(ge=limits.MIN_MAX_KPA, le=limits.CEILING_KPA,
                                    allow_inf_nan=False)] = limits.DEVICE_MAX_KPA
    slew_kpa_per_s: Annotated[float, Field(ge=limits.MIN_SLEW_KPA_PER_S,
                                           le=limits.MAX_SLEW_KPA_PER_S,
                                           allow_inf_nan=False)] = limits.SLEW_KPA_PER_S
    response_table: str | None = None
    #: The blocked-force fixture (``hardware.simulator.fixture``): the plate is fixed where
    #: these group pressures (kPa) bend it.
    fixture_base_kpa: tuple[Annotated[float, Field(ge=0.0, allow_inf_nan=False)],
                            Annotated[float, Field(ge=0.0, allow_inf_nan=False)],
                            Annotated[float, Field(ge=0.0, allow_inf_nan=False)]] | None = None
    duration_s: PositiveS | None = None

    def check(self) -> None:
        if self.fixture_base_kpa is not None and max(self.fixture_base_kpa) > self.max_kpa:
            raise ValueError(f"--fixture-base-kpa = {list(self.fixture_base_kpa)} is not "
                             f"allowed: each 0..--max-kpa ({self.max_kpa:g} kPa)")
        if self.port_file is None and self.tcp is None:
            raise ValueError("--port-file / --tcp = none given is not allowed: give at least "
                             "one")


class BenchSpec(_Spec):
    """``rig bench``: stream length, rate and round trips."""

    seconds: Annotated[float, Field(ge=1.0, le=3600, allow_inf_nan=False)] = 60.0
    rate_hz: Annotated[int, Field(ge=1, le=limits.MAX_SAMPLE_RATE_HZ)] = \
        limits.MAX_SAMPLE_RATE_HZ
    round_trips: Annotated[int, Field(ge=10, le=100_000)] = 500
    no_progress: bool = False
