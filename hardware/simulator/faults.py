"""Seeded fault injection for the simulator, and the log that accounts for every fault.

Spec (``--faults``): comma-separated items, times in seconds since the simulator started::

    corrupt=P          flip one byte of each device frame with probability P (0..1)
    drop=P             drop each device frame with probability P (0..1)
    stall=D@T          freeze the link both ways for D s at T s (bytes are held, not lost)
    disconnect@T       close the pty/socket at T s and reopen/accept again after 0.5 s
    disconnect=D@T     ... after D s (device frames sent meanwhile are lost)
    sensor=NAME@T      sensor NAME fails for good at T s: distance, imu, force0..2, pressure0..2
    stuck=CH@T         channel CH's (0..2) valve sticks fully open at T s (tests the latch)

Example: ``corrupt=0.001,drop=0.001,stall=2.0@5s,disconnect@10s,sensor=distance@3s``.
Every injected fault is written as one JSON line to the log stream and kept in
``FaultLog.events`` with the device sequence numbers it cost (and, for a dropped or corrupted
frame, its message type), so a test can check that the host lost exactly those frames and
nothing else, and tell a lost FAULT from one the device never sent.
"""

from __future__ import annotations

import json
import re
import sys
from collections import Counter
from dataclasses import dataclass, field

import numpy as np

from hardware.protocol import wire
from hardware.protocol.framing import FrameError, cobs_decode
from hardware.simulator.sim_hal import SENSOR_NAMES

DEFAULT_DISCONNECT_S = 0.5
_TIME = r"(\d+(?:\.\d*)?|\.\d+)s?"


@dataclass
class FaultPlan:
    """Parsed ``--faults`` spec (times in s)."""

    corrupt: float = 0.0
    drop: float = 0.0
    stalls: list[tuple[float, float]] = field(default_factory=list)  # (at_s, duration_s)
    disconnects: list[tuple[float, float]] = field(default_factory=list)  # (at_s, down_s)
    sensors: list[tuple[float, str]] = field(default_factory=list)  # (at_s, name)
    stuck: list[tuple[float, int]] = field(default_factory=list)  # (at_s, channel)

    def timed_events(self) -> list[tuple[float, str, object]]:
        """All scheduled faults as (at_s, kind, argument), in time order."""
        events = [(t, "stall", d) for t, d in self.stalls]
        events += [(t, "disconnect", d) for t, d in self.disconnects]
        events += [(t, "sensor", n) for t, n in self.sensors]
        events += [(t, "stuck", c) for t, c in self.stuck]
        return sorted(events, key=lambda e: e[0])


def _bad(item: str, why: str) -> ValueError:
    return ValueError(f"--faults item {item!r} is not allowed: {why}")


def parse_fault_spec(spec: str | None) -> FaultPlan:
    """Parse a ``--faults`` spec; errors name the item and what is allowed."""
    plan = FaultPlan()
    if not spec:
        return plan
    for raw in spec.split(","):
        item = raw.strip()
        if not item:
            continue
        if m := re.fullmatch(r"(corrupt|drop)=(\S+)", item):
            try:
                p = float(m.group(2))
            except ValueError:
                raise _bad(item, "probability must be a number in [0, 1]") from None
            if not 0.0 <= p <= 1.0:
                raise _bad(item, "probability must be in [0, 1]")
            setattr(plan, m.group(1), p)
        elif m := re.fullmatch(rf"stall={_TIME}@{_TIME}", item):
            duration = float(m.group(1))
            if not 0.0 < duration <= 600.0:
                raise _bad(item, "stall duration must be in (0, 600] s")
            plan.stalls.append((float(m.group(2)), duration))
        elif m := re.fullmatch(rf"disconnect(?:={_TIME})?@{_TIME}", item):
            down = float(m.group(1)) if m.group(1) else DEFAULT_DISCONNECT_S
            if not 0.0 < down <= 600.0:
                raise _bad(item, "disconnect duration must be in (0, 600] s")
            plan.disconnects.append((float(m.group(2)), down))
        elif m := re.fullmatch(rf"sensor=(\w+)@{_TIME}", item):
            if m.group(1) not in SENSOR_NAMES:
                raise _bad(item, f"sensor must be one of {list(SENSOR_NAMES)}")
            plan.sensors.append((float(m.group(2)), m.group(1)))
        elif m := re.fullmatch(rf"stuck=([0-2])@{_TIME}", item):
            plan.stuck.append((float(m.group(2)), int(m.group(1))))
        else:
            raise _bad(
                item,
                "use corrupt=P, drop=P, stall=D@Ts, disconnect[=D]@Ts, sensor=NAME@Ts, "
                "stuck=CH@Ts (P in [0, 1], times in s)",
            )
    return plan


class FaultLog:
    """Every injected fault: JSON lines on ``stream`` plus ``events`` and ``counts``."""

    def __init__(self, stream=None) -> None:
        self.stream = stream if stream is not None else sys.stderr
        self.events: list[dict] = []
        self.counts: Counter[str] = Counter()

    def log(self, kind: str, t_s: float, **fields) -> None:
        event = {"event": "fault", "kind": kind, "t_s": round(t_s, 6), **fields}
        self.events.append(event)
        self.counts[kind] += 1
        if self.stream is not False:
            print(json.dumps(event), file=self.stream, flush=True)

    def lost_seqs(self) -> set[int]:
        """Device sequence numbers the injected faults cost (dropped, corrupted, cut off)."""
        return lost_seqs_of(self.events)


def lost_seqs_of(events: list[dict]) -> set[int]:
    """Device sequence numbers that logged fault events cost (from the log or its JSON lines)."""
    lost: set[int] = set()
    for e in events:
        if e["kind"] in ("drop", "corrupt"):
            lost.add(e["seq"])
        lost.update(e.get("lost_seqs", ()))
    return lost


def _frame_body(frame: bytes) -> bytes | None:
    """The decoded body (header, payload, CRC) of one wire frame, None if it does not decode."""
    try:
        return cobs_decode(frame[:-1] if frame.endswith(b"\x00") else frame)
    except FrameError:
        return None


def frame_seq(frame: bytes) -> int | None:
    """Device sequence number of one wire frame (None if it does not decode)."""
    body = _frame_body(frame)
    return int.from_bytes(body[2:4], "little") if body is not None and len(body) >= 4 else None


def frame_type(frame: bytes) -> str | None:
    """Message type name (``wire.NAMES``) of one wire frame (None if it does not decode)."""
    body = _frame_body(frame)
    if body is None or len(body) < 2:
        return None
    return wire.NAMES.get(body[1], f"0x{body[1]:02X}")


class LinkFaults:
    """Per-frame drop/corrupt decisions on the device -> host stream (seeded)."""

    def __init__(self, plan: FaultPlan, log: FaultLog, seed: int) -> None:
        self.plan = plan
        self.log = log
        self.rng = np.random.default_rng([seed, 0x5EED])

    def apply(self, frame: bytes, t_s: float) -> bytes | None:
        """The frame as it goes on the wire: unchanged, corrupted, or None (dropped)."""
        if self.plan.drop and self.rng.random() < self.plan.drop:
            self.log.log("drop", t_s, seq=frame_seq(frame), type=frame_type(frame))
            return None
        if self.plan.corrupt and self.rng.random() < self.plan.corrupt:
            data = bytearray(frame)
            # Never touch the delimiter, so exactly this one frame is lost.
            pos = int(self.rng.integers(0, len(data) - 1))
            data[pos] ^= int(self.rng.integers(1, 256))
            self.log.log("corrupt", t_s, seq=frame_seq(frame), type=frame_type(frame),
                         offset=pos)
            return bytes(data)
        return frame
