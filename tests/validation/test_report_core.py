"""The report's core against independent references: metrics by hand, the statics' closed
form, an analytic area-weighted mean, a round trip of the fixture attitude, the cache."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest

from validation.report import fea_source, model_source, rig_source
from validation.report.curves import Claim, Curve, Quantity, claim_comparisons, compare


def test_compare_offset_lines_on_their_overlap():
    ref = Curve("experiment", "ref", [0.0, 10.0], [0.0, 10.0], "by hand")
    cur = Curve("model_paper", "model", [5.0, 20.0], [6.0, 21.0], "by hand")  # y = x + 1
    c = compare(ref, cur)
    assert c.x_range == (5.0, 10.0)  # the overlap of both spans
    assert c.rmse == pytest.approx(1.0) and c.max_abs == pytest.approx(1.0)
    assert c.percent_of_range == pytest.approx(100.0 * 1.0 / 5.0)  # ref spans 5..10 there


def test_compare_points_at_their_own_x_and_validity_range():
    ref = Curve("model_paper", "ref", np.linspace(0, 40, 81), np.linspace(0, 40, 81) ** 2, "x^2")
    pts = Curve("fea", "fea", [10.0, 20.0, 30.0], [110.0, 380.0, 900.0], "by hand",
                kind="points", valid=(0.0, 25.0))
    c = compare(ref, pts)
    assert c.points == 2 and c.x_range == (10.0, 25.0)
    # differences at x = 10 and 20: +10 and -20 (the reference is exact there: grid points)
    assert c.rmse == pytest.approx(math.sqrt((10.0**2 + 20.0**2) / 2))
    assert c.max_abs == pytest.approx(20.0)


def test_compare_disjoint_and_constant_references():
    a = Curve("experiment", "a", [0.0, 1.0], [1.0, 1.0], "flat")
    assert compare(a, Curve("fea", "b", [2.0, 3.0], [0.0, 1.0], "x")).rmse is None
    c = compare(a, Curve("fea", "c", [0.0, 1.0], [2.0, 2.0], "x"))
    assert c.rmse == pytest.approx(1.0) and c.percent_of_range is None


def test_claim_comparison_reads_the_curve_at_the_claim():
    q = Quantity("q", "t", "x", "y")
    q.add(Curve("model_paper", "m", [0.0, 40.0], [0.0, 80.0], "line", series="s"))
    q.claims.append(Claim("paper", 30.0, 50.0, "text", series="s"))
    (c,) = claim_comparisons(q)
    assert c.max_abs == pytest.approx(10.0) and c.percent_of_range == pytest.approx(20.0)


def test_curve_rejects_unknown_source_and_mismatched_lengths():
    with pytest.raises(ValueError, match="source"):
        Curve("guess", "x", [1.0], [1.0], "")
    with pytest.raises(ValueError, match="equal"):
        Curve("fea", "x", [1.0, 2.0], [1.0], "")


@pytest.mark.parametrize("alpha_deg", [15.0, 30.0])
def test_blocked_force_matches_the_closed_form_of_eq_20(alpha_deg):
    from model.parameters import DEFAULT_PARAMETERS as P

    for name, (bent_by, on) in model_source.FORCE_SERIES.items():
        f = model_source.blocked_force(P, alpha_deg, bent_by, on)
        # F_1 = sum_i dP_i (pi D^2 / 4) cos(alpha), dP in MPa (N/mm^2)
        expect = len(on) * f["increment_kpa"] / 1000.0 * math.pi * P.fae_diameter_mm**2 / 4 \
            * math.cos(math.radians(alpha_deg))
        np.testing.assert_allclose(f["force_n"], expect, rtol=1e-12, atol=1e-12, err_msg=name)


@pytest.mark.parametrize("bent_by", [(1,), (1, 2)])
def test_fixture_attitude_round_trips_through_the_forward_chain(bent_by):
    from model.chain import forward_chain
    from model.parameters import DEFAULT_PARAMETERS as P

    att = model_source.fixture_attitude(P, 30.0, bent_by)
    p = [att["base_kpa"] if g in bent_by else 0.0 for g in (1, 2, 3)]
    r = forward_chain(np.array(p), P)
    assert math.degrees(float(r.alpha_rad)) == pytest.approx(30.0, abs=1e-9)
    assert float(r.length_mm) == pytest.approx(att["length_mm"], abs=1e-9)


def test_top_mean_uz_is_the_ring_area_weighted_mean(tmp_path):
    import meshio

    # top at z = 2 from r = 0 to R = 3 with u_z = a + b r^2: mean over the disc a + b R^2 / 2
    a, b, R = 1.5, 0.4, 3.0
    r = np.linspace(0.0, R, 201)
    top = np.c_[r, np.full_like(r, 2.0), np.zeros_like(r)]
    bottom = np.c_[r, np.zeros_like(r), np.zeros_like(r)]
    points = np.r_[top, bottom]
    n = r.size
    cells = [[i, i + 1, n + i] for i in range(n - 1)]
    u = np.zeros((2 * n, 2))
    u[:n, 1] = a + b * r**2
    u[:n, 0] = 0.3  # radial motion must not enter
    meshio.write(tmp_path / "s.vtu", meshio.Mesh(points, [("triangle", cells)],
                                                 point_data={"displacement_mm": u}))
    got = fea_source.top_mean_uz(tmp_path / "s.vtu")
    assert got == pytest.approx(a + b * R**2 / 2, rel=1e-4)


def test_fae_elongation_prefers_the_case_output():
    res = fea_source.FeaResult("fae_axisym", "ran", summary={"steps": [
        {"pressure_kpa": {"cavity_L1": 10.0, "cavity_L2": 10.0}, "elongation_mm": 5.0},
        {"pressure_kpa": 20.0, "elongation_mm": 9.0}]})
    p, dl, _ = fea_source.fae_elongation(res)
    assert p.tolist() == [0.0, 10.0, 20.0] and dl.tolist() == [0.0, 5.0, 9.0]


@pytest.mark.slow
def test_cache_reuses_a_result_until_the_case_changes(tmp_path):
    example = Path(__file__).resolve().parents[2] / "fea" / "examples" / "thick_cylinder.toml"
    case_path = tmp_path / "cyl.toml"
    text = example.read_text() + "\n[output]\npng = false\nvtu = false\n"
    case_path.write_text(text)
    case = fea_source.CaseInput("cyl", case_path, "test")
    first = fea_source.run_or_load(case, tmp_path / "cache")
    assert first.status == "ran", first.reason
    second = fea_source.run_or_load(case, tmp_path / "cache")
    assert second.status == "cached"
    assert second.summary["steps"][-1]["inner_stretch"] == pytest.approx(
        first.summary["steps"][-1]["inner_stretch"], rel=1e-12)
    case_path.write_text(text + "\n# changed\n")
    assert fea_source.run_or_load(case, tmp_path / "cache").status == "ran"


def test_rig_database_points_become_series(tmp_path):
    from hardware.recorder import EventRow, RunDatabase

    db = RunDatabase(tmp_path / "runs.db")
    rid = db.create_run("single-sweep", {"groups": [1], "max_kpa": 20.0})
    rows = [EventRow(0.0, "point_done", {"point": k, "targets_kpa": [p, 0, 0], "label": lab,
                                         "p1_kpa": p + 0.1, "alpha_deg": 1.5 * p,
                                         "theta_deg": -60.0})
            for k, (p, lab) in enumerate([(0.0, "reference 0 kPa"), (10.0, "g"), (20.0, "g"),
                                          (0.0, "reference 0 kPa (end)")])]
    db.insert_events(rid, rows)
    db.finish_run(rid, "success")
    db.close()
    (run,) = rig_source.read_runs(tmp_path / "runs.db")
    x, alpha, _theta = rig_source.bending_points(run)["one group"]
    np.testing.assert_allclose(x, [0.1, 10.1, 20.1])  # measured means, end point dropped
    np.testing.assert_allclose(alpha, [0.0, 15.0, 30.0])
    with pytest.raises(ValueError, match="--run = 9"):
        rig_source.read_runs(tmp_path / "runs.db", [9])


def _robot_step(p: tuple[float, float, float], alpha_deg: float, theta_deg: float = 0.0,
                force_n=(0.0, 0.0, 0.0), held: bool = False) -> dict:
    a = math.radians(alpha_deg)
    rot = [[math.cos(a), 0.0, math.sin(a)], [0.0, 1.0, 0.0], [-math.sin(a), 0.0, math.cos(a)]]
    cavities = {f"cavity_E{g}_L{j}": p[g - 1] for g in (1, 2, 3) for j in (1, 2, 3)}
    return {"pressure_kpa": cavities, "rigid_bodies": {"platform_moving": {
        "alpha_deg": alpha_deg, "theta_deg": theta_deg, "rotation_matrix": rot,
        "force_n": list(force_n), "held": held}}}


def test_robot_steps_give_group_pressures_pose_and_normal_force():
    res = fea_source.FeaResult("robot_one_group", "ran", summary={"steps": [
        _robot_step((20.0, 0.0, 0.0), 30.0, -60.0, (1.0, 2.0, 3.0))]})
    a = fea_source.robot_attitudes(res)
    assert a["pressures_kpa"].tolist() == [[20.0, 0.0, 0.0]]
    assert a["alpha_deg"][0] == 30.0 and a["theta_deg"][0] == -60.0
    r = fea_source.robot_reactions(res)
    # normal of Ry(30 deg): (sin 30, 0, cos 30)
    assert r["force_n"][0] == pytest.approx(1.0 * 0.5 + 3.0 * math.cos(math.radians(30)))


def test_blocked_force_steps_become_increment_series():
    """The shipped case's order: bend freely with group 1, hold, raise one group after the
    other, come back while held, release and bend further for the next angle."""
    k = 0.68  # N/kPa along the normal

    def step(p, alpha, held=True, base=10.0):  # F1 = k * (sum(p) - base) + 2 N, on the normal
        c = math.cos(math.radians(alpha))
        return _robot_step(p, alpha, force_n=(0.0, 0.0, (2.0 + k * (sum(p) - base)) / c),
                           held=held)

    steps = [step((5.0, 0.0, 0.0), 7.8, held=False), step((10.0, 0.0, 0.0), 15.0, held=False)]
    steps += [step((10.0 + d, 0.0, 0.0), 15.0) for d in (5.0, 25.0)]  # group 1 raised
    steps += [step((35.0, d, 0.0), 15.0) for d in (10.0, 25.0)]  # then group 2
    steps += [step((22.0, 12.0, 0.0), 15.0), step((10.0, 0.0, 0.0), 15.0)]  # the way back
    steps += [step((16.0, 0.0, 0.0), 22.0, held=False),  # released: bend on (in no series)
              step((22.2, 0.0, 0.0), 30.0, held=False, base=22.2),
              step((47.2, 0.0, 0.0), 30.0, base=22.2)]
    res = fea_source.FeaResult("robot_blocked_force", "ran", summary={"steps": steps})
    found = fea_source.blocked_force_points(res, (15.0, 30.0))
    x, f = found[(15.0, 1, ())]
    np.testing.assert_allclose(x, [5.0, 25.0])  # the base (0, 0) is the free step before
    np.testing.assert_allclose(f, [k * 5.0, k * 25.0], rtol=1e-12, atol=1e-12)
    x, f = found[(15.0, 2, (1,))]
    np.testing.assert_allclose(x, [0.0, 10.0, 25.0])  # group 1 at the top, group 2 at 0..25
    np.testing.assert_allclose(f, [k * 25.0, k * 35.0, k * 50.0], rtol=1e-12)
    # groups 1 and 2 at the top start group 3's sweep (at 0); the way back is in no series
    assert found[(15.0, 3, (1, 2))][0].tolist() == [0.0]
    x, f = found[(30.0, 1, ())]
    np.testing.assert_allclose(x, [25.0])
    np.testing.assert_allclose(f, [k * 25.0], rtol=1e-12)
    assert set(found) == {(15.0, 1, ()), (15.0, 2, (1,)), (15.0, 3, (1, 2)), (30.0, 1, ()),
                          (30.0, 2, (1,))}
    assert not fea_source.blocked_force_points(res, (45.0,), tol_deg=1.0)


def test_the_force_figure_starts_each_fea_series_where_it_starts():
    """The first group's sweep starts at the free bend (0, 0); a later group's starts at the
    force the earlier groups' +25 kPa already make, not at 0."""
    from validation.report.build import force_quantities

    k = 0.68

    def step(p, held=True):
        return _robot_step(p, 15.0, force_n=(0.0, 0.0, k * (sum(p) - 10.0)
                                              / math.cos(math.radians(15.0))), held=held)

    steps = [step((10.0, 0.0, 0.0), held=False), step((22.5, 0.0, 0.0)),
             step((35.0, 0.0, 0.0)), step((35.0, 12.5, 0.0)), step((35.0, 25.0, 0.0))]
    res = fea_source.FeaResult("robot_blocked_force", "ran", summary={"steps": steps})
    (q15, _q30) = force_quantities({"robot_blocked_force": res}, None, [])
    fea = {c.series: c for c in q15.curves if c.source == "fea"}
    one = fea["bent by group 1, +group 1"]
    np.testing.assert_allclose(one.x, [0.0, 12.5, 25.0])
    np.testing.assert_allclose(one.y, [0.0, k * 12.5, k * 25.0], rtol=1e-12, atol=1e-12)
    two = fea["+group 2, group 1 held at +25 kPa"]
    np.testing.assert_allclose(two.x, [0.0, 12.5, 25.0])
    np.testing.assert_allclose(two.y, [k * 25.0, k * 37.5, k * 50.0], rtol=1e-12)


def test_model_force_of_a_held_group_adds_its_share():
    from model.parameters import DEFAULT_PARAMETERS as P

    f = model_source.blocked_force(P, 30.0, (1,), (2,), held=(1,))
    per_kpa = math.pi * P.fae_diameter_mm**2 / 4 * math.cos(math.radians(30)) / 1000.0
    np.testing.assert_allclose(f["force_n"], per_kpa * (25.0 + f["increment_kpa"]), rtol=1e-12)


def test_simulated_rig_that_does_not_start_is_named_with_its_kept_log(tmp_path, monkeypatch):
    from hardware.simulator import process
    from model.parameters import DEFAULT_PARAMETERS

    monkeypatch.setattr(process, "serve_command", lambda spec: [
        sys.executable, "-c", "import sys; sys.exit('bad response table')"])
    with pytest.raises(RuntimeError) as err:
        rig_source.simulated_runs(tmp_path, DEFAULT_PARAMETERS)
    log = tmp_path / "simulator-stderr.log"
    assert str(err.value).startswith("the report's simulated rig (python -m ")
    assert "exited with code 1" in str(err.value)
    assert str(err.value).endswith(f"it printed last: bad response table (log: {log})")
    assert not list(tmp_path.glob("runs-*.done"))  # a failed run is not cached as done
