"""The robot cases shipped in validation/cases: every one parses (its [part], the case spec
with the rigid bodies and stages), names only groups of the FEA-mesh contract, keeps the
model's group numbering, and the cheapest one runs end to end."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from fea.case import Case
from fea.case_stages import stage_steps
from fea.rotation import exp_map
from model.pose import platform_pose
from validation.cli.fea import case_from_dict
from validation.edge import files

CASES = Path(__file__).resolve().parents[2] / "validation" / "cases"
SHIPPED = ("fau_axisym", "fau_3d", "fae_axisym", "fae_3d", "robot_one_group", "robot_two_groups",
           "robot_hold_sweep", "robot_blocked_force")


def _groups(kind: str, analysis: str) -> set[str]:
    """The boundary and wire groups of the FEA-mesh contract (geometry.fea_mesh docstring)."""
    if kind == "robot":
        out = {"base", "top", "coil"} | {f"{s}_E{i}" for s in ("base", "top") for i in (1, 2, 3)}
        return out | {f"cavity_E{i}_L{j}" for i in (1, 2, 3) for j in (1, 2, 3)}
    layers = 1 if kind == "fau" else 3
    out = {"base", "top", "coil"} | {f"cavity_L{j}" for j in range(1, layers + 1)}
    return out | ({"axis"} if analysis == "axisymmetric" else set())


def _load(name: str):
    data = files.read_toml("CASE", CASES / f"{name}.toml")
    part = data.pop("part")
    if "reinforcement" not in Case.model_fields:
        data.pop("reinforcement")  # until the embed branch lands: the rest still checks
    stand_in = {"kind": "mesh", "file": "part.msh", "analysis": part["analysis"]}
    return part, case_from_dict({**data, "geometry": stand_in}, base_dir=CASES)


def test_every_case_is_shipped():
    assert sorted(p.stem for p in CASES.glob("*.toml")) == sorted(SHIPPED)


@pytest.mark.parametrize("name", SHIPPED)
def test_case_parses_and_names_contract_groups(name):
    part, case = _load(name)
    groups = _groups(part["kind"], part["analysis"])
    used = {c.boundary for c in case.load.cavity} | {c.boundary for c in case.constraint}
    used |= {b for rb in case.rigid_body for b in rb.boundary_names}
    used |= {r.group for r in getattr(case, "reinforcement", [])}
    assert used <= groups, used - groups
    assert case.rigid_body, "every shipped case has a rigid platform"
    if part["kind"] == "robot":
        assert [rb.name for rb in case.rigid_body] == ["platform_moving"]
        # fea keeps one tag per facet: the per-FAE faces (``top`` is their union in the .msh)
        assert case.rigid_body[0].boundary_names == ("top_E1", "top_E2", "top_E3")
        assert {c.boundary for c in case.constraint} == {"base_E1", "base_E2", "base_E3"}
    assert stage_steps(case.load) >= 1


@pytest.mark.parametrize("name", SHIPPED)
def test_part_table_is_valid(name):
    parts = pytest.importorskip("validation.parts", reason="the [part] table (geomesh branch)")
    parts.PartSpec.model_validate(_load(name)[0])


def _cavity_groups(case) -> dict[int, float]:
    """FAE group -> final pressure (kPa); every cavity of a group alike."""
    out: dict[int, set[float]] = {}
    for c in case.load.cavity:
        out.setdefault(int(c.boundary.split("_E")[1][0]), set()).add(c.pressure_kpa)
    assert all(len(v) == 1 for v in out.values())
    return {k: v.pop() for k, v in out.items()}


def test_robot_groups_follow_the_model_numbering():
    assert _cavity_groups(_load("robot_one_group")[1]) == {1: 40.0}
    assert _cavity_groups(_load("robot_two_groups")[1]) == {1: 40.0, 2: 40.0}
    for name in ("robot_one_group", "robot_two_groups"):
        assert len(_load(name)[1].load.cavity) == 3 * len(_cavity_groups(_load(name)[1]))


def test_hold_sweep_holds_group_one_while_group_two_is_swept():
    case = _load("robot_hold_sweep")[1]
    holds, sweeps = [], 0
    for stage in case.load.stage:
        e1 = {v for k, v in stage.pressure_kpa.items() if "_E1_" in k}
        e2 = {v for k, v in stage.pressure_kpa.items() if "_E2_" in k}
        assert not (e1 and e2)  # never both at once
        if e1:
            holds.append(e1.pop())
        if e2 == {40.0}:
            sweeps += 1
    assert holds == [10.0, 20.0, 30.0] and sweeps == 3


def test_blocked_force_pose_is_the_model_pose():
    """alpha = 30 deg at theta = -60 deg, L = 75 mm: the translation is model.pose's; the
    stages pose at 15 and 30 deg and load one, two, three groups at each angle."""
    case = _load("robot_blocked_force")[1]
    (body,) = case.rigid_body
    assert body.mode == "pose"
    position, rotation = platform_pose(math.radians(-60.0), math.radians(30.0), 75.0)
    reference = np.array([0.0, 0.0, 75.0])
    assert np.allclose(np.array(body.pose.translation_mm) + reference, position, atol=1e-4)
    assert np.allclose(exp_map(np.array(body.to_core().rotation_vector_rad)), rotation,
                       atol=1e-14)
    assert body.pose.alpha_deg == 30.0 and body.pose.theta_deg == -60.0
    fractions = [s.rigid_body["platform_moving"] for s in case.load.stage if s.rigid_body]
    assert fractions == [0.5, 1.0]
    loaded = [sorted({int(k.split("_E")[1][0]) for k, v in s.pressure_kpa.items() if v == 25.0})
              for s in case.load.stage if s.pressure_kpa and 25.0 in s.pressure_kpa.values()]
    assert loaded == [[1], [2], [3], [1], [2], [3]]


def test_fau_axisym_runs_end_to_end(tmp_path):
    """pasoro fea run on the cheapest shipped case: converges to 45 kPa with the rigid top's
    elongation and a free body's zero reaction."""
    pytest.importorskip("validation.parts", reason="the [part] table (geomesh branch)")
    pytest.importorskip("fea.case_reinforcement", reason="[[reinforcement]] (embed branch)")
    out = tmp_path / "out"
    proc = subprocess.run(
        [sys.executable, "-m", "validation.cli", "fea", "run", str(CASES / "fau_axisym.toml"),
         "--out", str(out), "--json"], capture_output=True, text=True, timeout=1500,
        env={**__import__("os").environ, "XDG_CACHE_HOME": str(tmp_path / "cache")})
    assert proc.returncode == 0, proc.stderr[-2000:]
    summary = json.loads(proc.stdout)
    assert summary["converged"]
    last = summary["steps"][-1]
    assert last["pressure_kpa"]["cavity_L1"] == pytest.approx(45.0)
    assert last["elongation_source"] == "rigid_body:platform_top"
    top = last["rigid_bodies"]["platform_top"]
    assert last["elongation_mm"] == top["translation_mm"][1] > 0.0
    # a free, unloaded plate: the mesh's force on it balances (relative to the cavity load)
    load = 0.045 * math.pi * 13.0**2  # p * the cavity's cross-section, order of magnitude (N)
    assert abs(top["force_n"][1]) < 1e-6 * load
