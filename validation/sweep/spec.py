"""The study file of ``pasoro sweep`` and its design points.

A study file (TOML; units as in case files: mm, kPa, degrees)::

    [study]
    case = "../cases/fau_axisym.toml"   # the base case, relative to the study file
    design = "grid"                     # "grid" | "list" | "lhs" (Latin hypercube)
    samples = 16                        # lhs only
    seed = 0                            # lhs only (randomness takes an explicit seed)

    [[parameter]]
    key = "part.fau.expansion_wall_thickness_mm"   # a dotted key of the case
    values = [1.0, 1.2]                            # grid / list
    [[parameter]]
    key = "material.stiffness_scale"
    low = 0.8                                      # lhs: bounds; grid: with count
    high = 1.2
    count = 3

    [metrics]
    elongation_at_kpa = [10.0, 20.0, 45.0]

A parameter key is any dotted key of the base case: a geometry table of its ``[part]``
(``part.fau.*``, ``part.fae.*``), the material (``material.name``, ``material.c10_mpa``,
``material.stiffness_scale``: a factor on every Yeoh coefficient) or the load
(``load.cavity_pressure_kpa``, ``load.steps``). Grid: the Cartesian product; list: the
values zipped (equal lengths); lhs: ``samples`` points of a scrambled Latin hypercube between
``low`` and ``high``.
"""

from __future__ import annotations

import hashlib
import itertools
import json
from dataclasses import dataclass
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, model_validator

Scalar = float | int | str | bool


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class ParameterSpec(_Strict):
    """One swept key: explicit ``values``, or ``low``/``high`` (with ``count`` for a grid)."""

    key: Annotated[str, Field(min_length=1, pattern=r"^[A-Za-z_][\w]*(\.[A-Za-z_][\w]*)+$")]
    values: Annotated[list[Scalar], Field(min_length=1, max_length=10000)] | None = None
    low: Annotated[float, Field(allow_inf_nan=False)] | None = None
    high: Annotated[float, Field(allow_inf_nan=False)] | None = None
    count: Annotated[int, Field(ge=2, le=1000)] | None = None

    @model_validator(mode="after")
    def _one_form(self) -> ParameterSpec:
        if self.values is not None and (self.low is not None or self.high is not None):
            raise ValueError("give values or low/high, not both")
        if self.values is None:
            if self.low is None or self.high is None:
                raise ValueError("give values, or both low and high")
            if not self.high > self.low:
                raise ValueError(f"high = {self.high} must be > low = {self.low}")
        return self


class StudyTable(_Strict):
    case: Annotated[str, Field(min_length=1)]
    design: Literal["grid", "list", "lhs"] = "grid"
    samples: Annotated[int, Field(ge=1, le=100000)] | None = None
    seed: Annotated[int, Field(ge=0)] = 0


class MetricsSpec(_Strict):
    """What each point reports besides the always-present metrics (see ``pipeline``)."""

    elongation_at_kpa: list[Annotated[float, Field(ge=0, le=1000, allow_inf_nan=False)]] = []


class StudySpec(_Strict):
    study: StudyTable
    parameter: Annotated[list[ParameterSpec], Field(min_length=1, max_length=20)]
    metrics: MetricsSpec = MetricsSpec()

    @model_validator(mode="after")
    def _design_fits(self) -> StudySpec:
        keys = [p.key for p in self.parameter]
        if len(set(keys)) != len(keys):
            dup = next(k for k in keys if keys.count(k) > 1)
            raise ValueError(f"parameter key {dup!r} is given twice")
        design = self.study.design
        if design == "lhs":
            if self.study.samples is None:
                raise ValueError("study.samples is required for design = 'lhs'")
            for p in self.parameter:
                if p.values is not None:
                    raise ValueError(f"parameter {p.key!r}: design = 'lhs' needs low/high")
        elif self.study.samples is not None:
            raise ValueError(f"study.samples is only for design = 'lhs', not {design!r}")
        if design == "grid":
            for p in self.parameter:
                if p.values is None and p.count is None:
                    raise ValueError(f"parameter {p.key!r}: a grid from low/high needs count")
        if design == "list":
            lengths = {len(p.values or []) for p in self.parameter}
            if any(p.values is None for p in self.parameter) or len(lengths) != 1:
                raise ValueError("design = 'list' needs values of equal length for every "
                                 "parameter")
        return self


@dataclass(frozen=True)
class Point:
    """One design point: its parameter values and the key of its inputs."""

    index: int
    params: dict[str, Scalar]
    key: str


def _as_python(value: Any) -> Scalar:
    if isinstance(value, np.generic):
        return value.item()
    return value


def design_values(spec: StudySpec) -> list[dict[str, Scalar]]:
    """The parameter values of every design point, in a stable order."""
    params = spec.parameter
    if spec.study.design == "lhs":
        from scipy.stats import qmc

        sampler = qmc.LatinHypercube(d=len(params), seed=spec.study.seed)
        unit = sampler.random(n=int(spec.study.samples or 1))
        lows = np.array([p.low for p in params], dtype=float)
        highs = np.array([p.high for p in params], dtype=float)
        scaled = qmc.scale(unit, lows, highs)
        return [{p.key: float(v) for p, v in zip(params, row, strict=True)} for row in scaled]
    axes = []
    for p in params:
        if p.values is not None:
            axes.append([_as_python(v) for v in p.values])
        else:
            axes.append([float(v) for v in np.linspace(p.low, p.high, int(p.count))])
    if spec.study.design == "list":
        keys = [p.key for p in params]
        return [dict(zip(keys, row, strict=True)) for row in zip(*axes, strict=True)]
    return [dict(zip([p.key for p in params], row, strict=True))
            for row in itertools.product(*axes)]


def point_key(base_case: dict[str, Any], params: dict[str, Scalar], metrics: MetricsSpec,
              version: str) -> str:
    """Hash of everything that determines a point's result (base case, values, metrics)."""
    blob = json.dumps({"case": base_case, "params": params,
                       "metrics": metrics.model_dump(), "version": version},
                      sort_keys=True, default=str)
    return hashlib.sha256(blob.encode()).hexdigest()[:20]


def design_points(spec: StudySpec, base_case: dict[str, Any], version: str) -> list[Point]:
    """The study's points, each keyed by the hash of its inputs."""
    return [Point(i, values, point_key(base_case, values, spec.metrics, version))
            for i, values in enumerate(design_values(spec))]
