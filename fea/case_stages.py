"""The case file's ``[[load.stage]]`` list: a multi-stage load as piecewise-linear load paths.

::

    [[load.stage]]                  # 1: pose the platform (the fixture), cavities at 0
    steps = 3
    rigid_body = {platform_moving = 1.0}
    [[load.stage]]                  # 2: then inflate group 1 to 25 kPa, the pose held
    steps = 5
    pressure_kpa = {cavity_E1_L1 = 25.0, cavity_E1_L2 = 25.0, cavity_E1_L3 = 25.0}

A stage's ``hold = ["platform_moving"]`` holds free rigid bodies through that stage at the
pose they had at its start (the paper's blocked-force fixture, Sec. V-C: bend with one group,
then fix the plate); their reaction is the fixture's force. A body not listed is free again.

Each stage ends at the values it lists: ``pressure_kpa`` per cavity (kPa, a boundary of a
``[[load.cavity]]`` table) and ``rigid_body`` per body (the fraction, 0..1, of its prescribed
pose and its load reached). What a stage does not list holds its value; everything starts at
0. A cavity's ``[[load.cavity]] pressure_kpa`` must equal its value after the last stage that
lists it (the file states the final load). A load no stage lists ramps over the whole run.
The stages' ``steps`` add up to the run's load steps (so ``load.steps`` is not given); stage
k ends at load factor (steps of stages 1..k) / (all steps).
"""

from __future__ import annotations

from typing import Annotated, Any

from pydantic import BaseModel, ConfigDict, Field

from fea.load_path import LoadPath


class StageKeyError(ValueError):
    """A cross-table failure naming its key from the case file's root (the edge,
    ``validation.edge.errors``, reads ``loc``, ``absolute``, ``value`` and ``why``)."""

    def __init__(self, loc: tuple, value: Any, why: str) -> None:
        self.loc, self.absolute, self.value, self.why = loc, True, value, why
        super().__init__(why)


class StageSpec(BaseModel):
    """One ``[[load.stage]]`` table (module doc)."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    steps: Annotated[int, Field(ge=1, le=10000, strict=True)] = 4
    pressure_kpa: dict[str, Annotated[float, Field(allow_inf_nan=False)]] = {}
    rigid_body: dict[str, Annotated[float, Field(ge=0.0, le=1.0)]] = {}
    hold: list[str] = []


def check_stages(load: Any, rigid_body_names: list[str], free_bodies: list[str]) -> None:
    """Cross-table checks of ``load.stage`` (``StageKeyError`` naming the key);
    ``free_bodies``: the names of mode "free" (the only ones a stage may hold)."""
    stages: list[StageSpec] = load.stage or []
    if not stages:
        return
    if "steps" in load.model_fields_set:
        raise StageKeyError(("load", "steps"), load.steps,
                            "not with [[load.stage]]: each stage has its steps")
    if load.volume_control is not None:
        raise StageKeyError(("load", "stage"), "[...]", "not with load.volume_control")
    cavities = {c.boundary: c.pressure_kpa for c in (load.cavity or [])}
    last: dict[str, float] = {}
    for i, stage in enumerate(stages):
        for name, value in stage.pressure_kpa.items():
            if name not in cavities:
                raise StageKeyError(("load", "stage", i, "pressure_kpa", name), value,
                                    f"not a [[load.cavity]] boundary ({sorted(cavities)})")
            last[name] = value
        for name in stage.rigid_body:
            if name not in rigid_body_names:
                raise StageKeyError(("load", "stage", i, "rigid_body", name),
                                    stage.rigid_body[name],
                                    f"not a [[rigid_body]] name ({sorted(rigid_body_names)})")
        for j, name in enumerate(stage.hold):
            if name not in free_bodies:
                raise StageKeyError(("load", "stage", i, "hold", j), name,
                                    f"not a [[rigid_body]] of mode 'free' ({sorted(free_bodies)})")
    for i, c in enumerate(load.cavity or []):
        if c.boundary in last and last[c.boundary] != c.pressure_kpa:
            raise StageKeyError(("load", "cavity", i, "pressure_kpa"), c.pressure_kpa,
                                f"its last stage ends at {last[c.boundary]} kPa")


def stage_steps(load: Any) -> int:
    """The run's load steps: the stages' sum, else ``load.steps``."""
    return sum(s.steps for s in load.stage) if load.stage else load.steps


def _path(stages: list[StageSpec], values: list[float | None]) -> LoadPath:
    """Knots (t, f) through the stage ends; ``None`` holds the previous value."""
    total = sum(s.steps for s in stages)
    knots = [(0.0, 0.0)]
    done, value = 0, 0.0
    for stage, v in zip(stages, values, strict=True):
        done += stage.steps
        value = value if v is None else v
        knots.append((1.0 if done == total else done / total, value))
    return tuple(knots)


def pressure_path(load: Any, boundary: str) -> tuple[float, LoadPath | None]:
    """(scale in MPa, path of fractions) of a cavity's staged pressure; (final MPa, None)
    for a cavity no stage lists."""
    stages: list[StageSpec] = load.stage or []
    final = next(c.pressure_kpa for c in load.cavity if c.boundary == boundary)
    values = [s.pressure_kpa.get(boundary) for s in stages]
    if not any(v is not None for v in values):
        return final / 1000.0, None
    peak = max(abs(v) for v in values if v is not None) or 1.0
    path = _path(stages, [None if v is None else v / peak for v in values])
    return peak / 1000.0, path


def body_path(load: Any, name: str) -> LoadPath | None:
    """The path of a rigid body's prescribed motion and load (None: no stage lists it)."""
    stages: list[StageSpec] = load.stage or []
    values = [s.rigid_body.get(name) for s in stages]
    if not any(v is not None for v in values):
        return None
    return _path(stages, values)


def body_holds(load: Any, name: str) -> tuple[tuple[float, float], ...]:
    """The load-factor intervals over which consecutive stages hold a body (``hold``)."""
    stages: list[StageSpec] = load.stage or []
    total = sum(s.steps for s in stages)
    out: list[tuple[float, float]] = []
    done = 0
    for stage in stages:
        t0, done = done / total, done + stage.steps
        if name in stage.hold:
            t1 = done / total
            out[-1:] = [(out[-1][0], t1)] if out and out[-1][1] == t0 else [*out[-1:], (t0, t1)]
    return tuple(out)
