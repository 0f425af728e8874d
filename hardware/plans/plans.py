"""Plans of the paper's experiments (section VI): lists of set-points with a settling dwell.

- ``single-sweep``: one group from 0 to ``max_kpa`` in ``step_kpa`` steps (Fig. 19a).
- ``double-sweep``: two groups at equal pressure, 0 to ``max_kpa`` (Fig. 19a).
- ``hold-sweep``: the first group held at each of ``hold_kpa`` (default 10 / 20 / 30 kPa)
  while the second sweeps 0 to ``max_kpa`` (Fig. 19b).
- ``step``: baseline at 0, a step of the groups to ``step_to_kpa`` (default ``max_kpa``),
  then a step back to 0, each held ``dwell_s``: the step response.
- ``blocked-force``: the base group is inflated to ``base_kpa`` to bend the platform to the
  angle at which the operator fixes the stressed plate (15 or 30 deg in the paper; the
  paper gives no pressure, so ``base_kpa`` is an input); then 1, 2 and 3 groups (the sets
  in ``group_sets``) are incremented together from there in ``step_kpa`` steps up to
  ``max_kpa`` (Figs. 21-24). The first point holds ``fixture_s`` for fixing the plate.

Every plan starts and ends at 0 kPa so the recording contains the unloaded reference.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, replace

from hardware import limits

PROTOCOLS = ("single-sweep", "double-sweep", "hold-sweep", "step", "blocked-force")

#: Minimum dwell: the device's slew limit (100 kPa/s) and valve lag need some time to settle.
MIN_DWELL_S = 0.05
MAX_POINTS = 10_000
#: Groups used when ``--groups`` is not given (blocked-force uses ``group_sets`` instead).
DEFAULT_GROUPS: dict[str, tuple[int, ...]] = {
    "single-sweep": (1,),
    "double-sweep": (1, 2),
    "hold-sweep": (1, 2),
    "step": (1,),
}


@dataclass(frozen=True)
class PlanPoint:
    """One set-point: ``targets_kpa`` of channels 0-2, held ``dwell_s`` (s)."""

    index: int
    targets_kpa: tuple[float, float, float]
    dwell_s: float
    label: str


@dataclass(frozen=True)
class PlanParameters:
    """Inputs of every protocol (kPa, s; groups are the paper's 1, 2, 3)."""

    max_kpa: float = limits.PLAN_MAX_KPA
    step_kpa: float = 5.0
    dwell_s: float = 2.0
    groups: tuple[int, ...] = ()
    hold_kpa: tuple[float, ...] = (10.0, 20.0, 30.0)
    step_to_kpa: float | None = None
    base_kpa: float = 10.0
    base_group: int = 1
    group_sets: tuple[tuple[int, ...], ...] = ((1,), (1, 2), (1, 2, 3))
    fixture_s: float | None = None

    def to_dict(self) -> dict:
        return asdict(self)

    def resolved(self, protocol: str) -> PlanParameters:
        """These parameters with the protocol's default groups filled in (what a run stores)."""
        if self.groups or protocol not in DEFAULT_GROUPS:
            return self
        return replace(self, groups=DEFAULT_GROUPS[protocol])

    @classmethod
    def from_dict(cls, data: dict) -> PlanParameters:
        known = set(cls.__dataclass_fields__)
        unknown = set(data) - known
        if unknown:
            raise ValueError(f"plan parameters {sorted(unknown)} are not allowed: {sorted(known)}")
        d = dict(data)
        for key in ("groups", "hold_kpa"):
            if key in d:
                d[key] = tuple(d[key])
        if "group_sets" in d:
            d["group_sets"] = tuple(tuple(s) for s in d["group_sets"])
        return cls(**d)


@dataclass
class _Builder:
    dwell_s: float
    points: list[PlanPoint] = field(default_factory=list)

    def add(self, targets: list[float], label: str, dwell_s: float | None = None) -> None:
        if len(self.points) >= MAX_POINTS:
            raise ValueError(f"plan points > {MAX_POINTS} is not allowed: use a larger step_kpa")
        t = (float(targets[0]), float(targets[1]), float(targets[2]))
        self.points.append(
            PlanPoint(len(self.points), t, self.dwell_s if dwell_s is None else dwell_s, label)
        )


def _check_positive(name: str, value: float, upper: float | None = None) -> None:
    if not math.isfinite(value) or value <= 0 or (upper is not None and value > upper):
        limit = f"0 < {name} <= {upper:g}" if upper is not None else f"{name} > 0"
        raise ValueError(f"{name} = {value} is not allowed: {limit}")


def _check_groups(groups: tuple[int, ...], count: int | None, what: str) -> tuple[int, ...]:
    if any(g not in (1, 2, 3) for g in groups) or len(set(groups)) != len(groups):
        raise ValueError(f"groups = {list(groups)} is not allowed: distinct groups from 1, 2, 3")
    if count is not None and len(groups) != count:
        raise ValueError(
            f"groups = {list(groups)} is not allowed: {what} needs exactly {count} group(s)"
        )
    return groups


def sweep_levels(max_kpa: float, step_kpa: float, start_kpa: float = 0.0) -> list[float]:
    """``start, start+step, ...`` up to and including ``max_kpa`` (the last step may be short)."""
    n = math.floor((max_kpa - start_kpa) / step_kpa + 1e-9)
    levels = [start_kpa + i * step_kpa for i in range(n + 1)]
    if max_kpa - levels[-1] > 1e-9:
        levels.append(max_kpa)
    return [round(v, 9) for v in levels]


def build_plan(protocol: str, p: PlanParameters) -> list[PlanPoint]:
    """The validated plan of ``protocol``; ``ValueError`` names the bad flag before any I/O."""
    if protocol not in PROTOCOLS:
        raise ValueError(f"PROTOCOL = {protocol!r} is not allowed: one of {', '.join(PROTOCOLS)}")
    _check_positive("max_kpa", p.max_kpa, limits.CEILING_KPA)
    _check_positive("step_kpa", p.step_kpa, p.max_kpa)
    if not (math.isfinite(p.dwell_s) and MIN_DWELL_S <= p.dwell_s <= 3600):
        raise ValueError(f"dwell_s = {p.dwell_s} is not allowed: {MIN_DWELL_S} to 3600 s")
    p = p.resolved(protocol)
    b = _Builder(p.dwell_s)
    zero = [0.0, 0.0, 0.0]
    b.add(zero, "reference 0 kPa")
    if protocol in ("single-sweep", "double-sweep"):
        need = 1 if protocol == "single-sweep" else 2
        groups = _check_groups(p.groups, need, protocol)
        for level in sweep_levels(p.max_kpa, p.step_kpa)[1:]:
            t = [level if ch + 1 in groups else 0.0 for ch in range(3)]
            b.add(t, f"groups {'+'.join(map(str, groups))} at {level:g} kPa")
    elif protocol == "hold-sweep":
        hold, sweep = _check_groups(p.groups, 2, protocol)
        if not p.hold_kpa:
            raise ValueError("hold_kpa = [] is not allowed: give at least one level")
        for h in p.hold_kpa:
            if not (math.isfinite(h) and 0 < h <= p.max_kpa):
                raise ValueError(
                    f"hold_kpa = {h} is not allowed: 0 < hold <= max_kpa ({p.max_kpa:g})"
                )
            for level in sweep_levels(p.max_kpa, p.step_kpa):
                t = [0.0, 0.0, 0.0]
                t[hold - 1], t[sweep - 1] = h, level
                b.add(t, f"group {hold} held {h:g} kPa, group {sweep} at {level:g} kPa")
    elif protocol == "step":
        groups = _check_groups(p.groups, None, protocol)
        if not groups:
            raise ValueError("groups = [] is not allowed: step needs at least one group")
        level = p.max_kpa if p.step_to_kpa is None else p.step_to_kpa
        _check_positive("step_to_kpa", level, p.max_kpa)
        b.add([level if ch + 1 in groups else 0.0 for ch in range(3)], f"step up to {level:g} kPa")
    else:  # blocked-force
        _check_groups((p.base_group,), 1, "the base group")
        if not (math.isfinite(p.base_kpa) and 0 < p.base_kpa < p.max_kpa):
            raise ValueError(
                f"base_kpa = {p.base_kpa} is not allowed: 0 < base < max_kpa ({p.max_kpa:g})"
            )
        if not p.group_sets:
            raise ValueError("group_sets = [] is not allowed: give at least one set")
        base = [0.0, 0.0, 0.0]
        base[p.base_group - 1] = p.base_kpa
        fixture = p.dwell_s if p.fixture_s is None else p.fixture_s
        if not (math.isfinite(fixture) and fixture >= MIN_DWELL_S):
            raise ValueError(f"fixture_s = {fixture} is not allowed: >= {MIN_DWELL_S} s")
        b.add(base, f"bend with group {p.base_group} at {p.base_kpa:g} kPa: fix the plate", fixture)
        for gs in p.group_sets:
            gs = _check_groups(tuple(gs), None, "a group set")
            top = p.max_kpa - max(base[g - 1] for g in gs)
            for inc in sweep_levels(top, p.step_kpa)[1:]:
                t = [base[ch] + inc if ch + 1 in gs else base[ch] for ch in range(3)]
                b.add(t, f"groups {'+'.join(map(str, gs))} +{inc:g} kPa")
            b.add(base, f"back to base after groups {'+'.join(map(str, gs))}")
    b.add(zero, "reference 0 kPa (end)")
    return b.points
