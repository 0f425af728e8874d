"""Plans of the paper's protocols: set-point sequences checked against hand-written lists."""

from __future__ import annotations

import pytest

from hardware.host import check_setpoints
from hardware.plans import PlanParameters, build_plan
from hardware.plans.plans import sweep_levels


def targets(protocol, **kw):
    return [p.targets_kpa for p in build_plan(protocol, PlanParameters(**kw))]


def test_sweep_levels_include_the_maximum():
    assert sweep_levels(30, 10) == [0, 10, 20, 30]
    assert sweep_levels(25, 10) == [0, 10, 20, 25]
    assert sweep_levels(0.3, 0.1) == [0, 0.1, 0.2, 0.3]  # no float drift past max


def test_single_and_double_sweep():
    assert targets("single-sweep", max_kpa=20, step_kpa=10, groups=(2,)) == [
        (0, 0, 0), (0, 10, 0), (0, 20, 0), (0, 0, 0)]
    assert targets("double-sweep", max_kpa=20, step_kpa=10) == [
        (0, 0, 0), (10, 10, 0), (20, 20, 0), (0, 0, 0)]


def test_hold_sweep_holds_10_20_30_while_other_group_sweeps():
    t = targets("hold-sweep", max_kpa=30, step_kpa=15, groups=(3, 1))
    assert t[1:-1] == [(0, 0, h) if s == 0 else (s, 0, h)
                       for h in (10, 20, 30) for s in (0, 15, 30)]


def test_step_and_blocked_force():
    plan = build_plan("step", PlanParameters(max_kpa=40, step_to_kpa=25, groups=(1, 3),
                                             dwell_s=3))
    assert [p.targets_kpa for p in plan] == [(0, 0, 0), (25, 0, 25), (0, 0, 0)]
    assert all(p.dwell_s == 3 for p in plan)
    t = targets("blocked-force", max_kpa=30, step_kpa=10, base_kpa=10,
                group_sets=((1,), (1, 2, 3)))
    assert t == [
        (0, 0, 0), (10, 0, 0),  # reference, bend to the fixture angle
        (20, 0, 0), (30, 0, 0), (10, 0, 0),  # group 1 incremented
        (20, 10, 10), (30, 20, 20), (10, 0, 0),  # 1+2+3 incremented together
        (0, 0, 0),
    ]
    fixture = build_plan("blocked-force", PlanParameters(fixture_s=9.0))[1]
    assert fixture.dwell_s == 9.0 and "fix the plate" in fixture.label


def test_resolved_parameters_name_the_default_groups():
    """What a run stores: the groups the plan used, not the empty 'use the default'."""
    assert PlanParameters().resolved("single-sweep").groups == (1,)
    assert PlanParameters().resolved("double-sweep").groups == (1, 2)
    assert PlanParameters().resolved("hold-sweep").groups == (1, 2)
    assert PlanParameters().resolved("step").groups == (1,)
    assert PlanParameters().resolved("blocked-force").groups == ()  # uses group_sets
    assert PlanParameters(groups=(3,)).resolved("single-sweep").groups == (3,)
    # resolving changes nothing about the plan
    assert targets("single-sweep", max_kpa=10, step_kpa=10) == [
        (0, 0, 0), (10, 0, 0), (0, 0, 0)]


@pytest.mark.parametrize(
    ("protocol", "kw", "match"),
    [
        ("twist", {}, "PROTOCOL = 'twist'"),
        ("single-sweep", {"max_kpa": -1}, "max_kpa = -1"),
        ("single-sweep", {"step_kpa": 0}, "step_kpa = 0"),
        ("single-sweep", {"dwell_s": 0.0}, "dwell_s = 0.0"),
        ("single-sweep", {"groups": (1, 2)}, "exactly 1 group"),
        ("double-sweep", {"groups": (1, 4)}, r"groups = \[1, 4\]"),
        ("hold-sweep", {"hold_kpa": (10, 50)}, "hold_kpa = 50"),
        ("step", {"step_to_kpa": 31}, "step_to_kpa = 31"),
        ("blocked-force", {"base_kpa": 30}, "base_kpa = 30"),
    ],
)
def test_bad_plan_inputs_name_the_field(protocol, kw, match):
    with pytest.raises(ValueError, match=match):
        build_plan(protocol, PlanParameters(**kw))


def test_every_plan_stays_within_max_and_parameters_round_trip():
    for protocol in ("single-sweep", "double-sweep", "hold-sweep", "step", "blocked-force"):
        p = PlanParameters(max_kpa=30, step_kpa=7)
        for point in build_plan(protocol, p):
            check_setpoints(point.targets_kpa, 30)
        assert PlanParameters.from_dict(p.to_dict()) == p


def test_host_refuses_setpoints_above_max_naming_channel_value_limit():
    with pytest.raises(ValueError, match=r"channel 2 = 31 kPa is not allowed: 0 to 30 kPa"):
        check_setpoints((0, 10, 31), 30)
    with pytest.raises(ValueError, match="channel 0 = nan"):
        check_setpoints((float("nan"), 0, 0), 30)
    with pytest.raises(ValueError, match="channel 1 = -1"):
        check_setpoints((0, -1, 0), 30)
