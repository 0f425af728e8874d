"""The robot cases shipped in validation/cases: every one parses (its [part], the case spec
with the rigid bodies and stages), names only groups of the FEA-mesh contract, keeps the
model's group numbering, and the cheapest one runs end to end."""

from __future__ import annotations

import hashlib
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from fea.case import Case
from fea.case_stages import stage_steps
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


def test_blocked_force_holds_the_bend_of_group_1():
    """The paper's fixture (Sec. V-C): a free stage bends with group 1 alone, the plate is
    held, groups 1, 2, 3 gain +25 kPa in turn, and the hold ends only back at its base (so
    the release is at equilibrium)."""
    from fea.case_stages import body_holds

    case = _load("robot_blocked_force")[1]
    (body,) = case.rigid_body
    assert body.mode == "free" and body.name == "platform_moving"
    stages = case.load.stage
    assert len(body_holds(case.load, body.name)) == 2
    level = np.zeros(3)
    groups = []  # per stage: group pressures after it, and whether it holds
    for st in stages:
        for k, v in st.pressure_kpa.items():
            level[int(k.split("_E")[1][0]) - 1] = v
        groups.append((level.copy(), "platform_moving" in st.hold))
    bases, raised = [], []
    for k, (after, held) in enumerate(groups):
        before = groups[k - 1][0] if k else np.zeros(3)
        if not held:
            assert np.all(after[1:] == 0.0) and after[0] > before[0]  # group 1 bends alone
            assert k == 0 or np.array_equal(before, bases[-1])  # released at its base
            bases.append(after)
        else:
            up = np.flatnonzero(after > before)
            if up.size:
                assert after[up[0]] - bases[-1][up[0]] == pytest.approx(25.0)
                raised.append(int(up[0]) + 1)
    assert [b[0] for b in bases] == [10.0, 22.2]
    assert raised == [1, 2, 3, 1, 2, 3]
    assert np.allclose(groups[-1][0], bases[-1] + 25.0)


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
    # the case text's hash, so a result given to the report can be matched to its case
    want = hashlib.sha256((CASES / "fau_axisym.toml").read_bytes()).hexdigest()
    assert summary["case_sha256"] == want
    last = summary["steps"][-1]
    assert last["pressure_kpa"]["cavity_L1"] == pytest.approx(45.0)
    assert last["elongation_source"] == "rigid_body:platform_top"
    top = last["rigid_bodies"]["platform_top"]
    assert last["elongation_mm"] == top["translation_mm"][1] > 0.0
    # a free, unloaded plate: the mesh's force on it balances (relative to the cavity load)
    load = 0.045 * math.pi * 13.0**2  # p * the cavity's cross-section, order of magnitude (N)
    assert abs(top["force_n"][1]) < 1e-6 * load
