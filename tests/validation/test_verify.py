"""``pasoro verify``: the command's contract, and checks that measure what they claim."""

from __future__ import annotations

import dataclasses
import json
import math
import subprocess
import sys

import numpy as np
import pytest

from model import chain
from model.parameters import KPA_PER_MPA
from validation.cli import run
from validation.verify import catalogue, fea_closed_forms, fea_vs_model, model_identities
from validation.verify.core import REFERENCES, Check, Measurement, run_check, select

ROW_KEYS = {"name", "verifies", "reference", "tolerance", "value", "passed", "status"}


def run_json(capsys, *argv: str) -> tuple[int, dict]:
    code = run(["verify", *argv, "--json"])
    out = capsys.readouterr().out
    return code, json.loads(out)


def test_quick_catalogue_has_25_checks_covering_every_group(capsys):
    code, listed = run_json(capsys, "--list")
    assert code == 0
    names = [c["name"] for c in listed["checks"]]
    assert len(names) >= 25 and len(set(names)) == len(names)
    for prefix in ("fea.cylinder.", "fea.sphere.3d", "fea.sphere.axisymmetric",
                   "fea.homogeneous.uniaxial", "fea.homogeneous.equibiaxial",
                   "fea.homogeneous.pure_shear", "fea.cylinder.plane_strain.convergence_order",
                   "tangent.material", "tangent.system", "materials.", "model.", "rig.",
                   "fea-vs-model."):
        assert any(n.startswith(prefix) for n in names), prefix
    assert all(c["reference"] in REFERENCES for c in listed["checks"])
    code, full = run_json(capsys, "--list", "--full")
    assert len(full["checks"]) > len(names)  # --full adds the finer variants


def test_json_contract_and_exit_0(capsys):
    code, out = run_json(capsys, "--only", "model.*")
    assert code == 0
    assert {"checks", "passed", "failed", "wall_s"} <= set(out)
    assert out["passed"] == len(out["checks"]) >= 10 and out["failed"] == 0
    for row in out["checks"]:
        assert set(row) >= ROW_KEYS and row["passed"] is True
        assert math.isfinite(row["value"]) and math.isfinite(row["tolerance"])


def _failing(name: str = "zz.injected.fails") -> Check:
    return Check(name, "an injected check above its tolerance", "closed form", 1e-3,
                 lambda: Measurement(2e-3))


def test_a_failing_check_exits_1_and_is_reported(capsys, monkeypatch):
    monkeypatch.setattr(catalogue, "EXTRA", [_failing()])
    code, out = run_json(capsys, "--only", "zz.*,model.law.*")
    assert code == 1
    rows = {r["name"]: r for r in out["checks"]}
    assert rows["zz.injected.fails"]["passed"] is False
    assert rows["zz.injected.fails"]["value"] == pytest.approx(2e-3)
    assert rows["model.law.fit_round_trip"]["passed"] is True
    assert out["failed"] == 1 and out["passed"] == 1
    # the human table says so too, with the same exit code
    assert run(["verify", "--only", "zz.*"]) == 1
    text = capsys.readouterr().out
    assert "zz.injected.fails" in text and "FAIL" in text and "failed: 1" in text


def test_a_check_that_raises_is_an_error_and_fails_the_run(capsys, monkeypatch):
    def broken() -> Measurement:
        raise ZeroDivisionError("boom")

    monkeypatch.setattr(catalogue, "EXTRA", [Check("zz.broken", "raises", "closed form", 1.0,
                                                   broken)])
    code, out = run_json(capsys, "--only", "zz.broken")
    assert code == 1
    (row,) = out["checks"]
    assert row["status"] == "error" and row["passed"] is False and "boom" in row["message"]


def test_fea_vs_model_without_results_is_skipped_not_passed(capsys):
    code, out = run_json(capsys, "--only", "fea-vs-model.*")
    assert code == 0
    (row,) = out["checks"]
    assert row["status"] == "skipped" and row["passed"] is False and row["value"] is None
    assert out["skipped"] == 1 and out["passed"] == 0 and out["failed"] == 0


def test_only_filters_by_glob_repeated_and_comma_separated(capsys):
    _, one = run_json(capsys, "--only", "model.statics.*", "--list")
    names = [c["name"] for c in one["checks"]]
    assert names and all(n.startswith("model.statics.") for n in names)
    _, two = run_json(capsys, "--only", "model.statics.*", "--only", "tangent.material.*",
                      "--list")
    _, comma = run_json(capsys, "--only", "model.statics.*,tangent.material.*", "--list")
    assert two == comma
    assert {c["name"] for c in two["checks"]} == set(names) | {
        "tangent.material.stress", "tangent.material.tangent"}


@pytest.mark.parametrize(("argv", "message"), [
    (["--quick", "--full"], "not allowed with argument"),
    (["--only", ""], "--only = '' is not allowed: empty pattern"),
    (["--only", "no.such.check*"], "--only = 'no.such.check*' is not allowed: matches no"),
    (["--results", "/no/such/dir"], "--results = '/no/such/dir' is not allowed"),
    (["--bogus"], "unrecognized arguments"),
])
def test_bad_flags_exit_2_with_one_line(capsys, argv, message):
    assert run(["verify", *argv, "--json"]) == 2
    captured = capsys.readouterr()
    assert captured.out == "" and captured.err.count("\n") == 1 and message in captured.err


def test_a_perturbed_tolerance_fails():
    check = next(c for c in model_identities.checks() if c.name == "model.chain.round_trip")
    ok = run_check(check)
    assert ok.passed and ok.value > 0
    tight = run_check(dataclasses.replace(check, tolerance=ok.value / 10))
    assert tight.status == "failed" and tight.value == pytest.approx(ok.value)


def test_cylinder_check_fails_when_the_reference_is_off_by_one_percent():
    # The FE stretch is compared with the closed form at 1.01 x the applied pressure: the check
    # must see the 1 % load error (its tolerance is far below the induced stretch error).
    good = run_check(fea_closed_forms.cylinder_check())
    bad = run_check(fea_closed_forms.cylinder_check(pressure_scale=1.01))
    assert good.passed and bad.status == "failed"
    assert bad.value > 10 * good.value


def test_capped_tube_check_fails_when_the_cap_load_is_off_by_five_percent():
    # a free cap loaded 5 % above p pi a^2 stretches the tube past Rivlin's lambda_z
    good = run_check(fea_closed_forms.capped_tube_check())
    bad = run_check(fea_closed_forms.capped_tube_check(cap_load_scale=1.05))
    assert good.passed and bad.status == "failed"
    assert bad.value > 10 * good.value


def test_every_quick_check_name_unique_and_levels_select():
    checks = catalogue.all_checks()
    quick, full = select(checks, "quick"), select(checks, "full")
    assert set(c.name for c in quick) < set(c.name for c in full)
    assert all(c.level == "quick" for c in quick)


def _robot_results(tmp_path, alpha_offset_deg: float, name: str = "robot_one_group",
                   theta_offset_deg: float = 0.0):
    p_kpa = np.array([[p, 0.0, 0.0] for p in (0, 10, 20, 30, 40)] + [[70.0, 0.0, 0.0]])
    r = chain.forward(p_kpa[:-1] / KPA_PER_MPA)
    alpha = [*(np.degrees(r.alpha_rad) + alpha_offset_deg), 99.0]
    theta = [*(np.degrees(r.theta_rad) + theta_offset_deg), 0.0]
    path = tmp_path / f"{name}.json"
    path.write_text(json.dumps({"case": name, "pressures_kpa": p_kpa.tolist(),
                                "alpha_deg": alpha, "theta_deg": theta}))
    return tmp_path


def test_fea_vs_model_reads_results_and_reports_difference_and_range(tmp_path, capsys):
    results = _robot_results(tmp_path, 3.0, theta_offset_deg=-5.0)
    code, out = run_json(capsys, "--only", "fea-vs-model.*", "--results", str(results))
    assert code == 0
    row, theta = out["checks"]
    assert row["name"] == "fea-vs-model.robot.robot_one_group.alpha" and row["passed"]
    assert theta["name"] == "fea-vs-model.robot.robot_one_group.theta" and theta["passed"]
    # theta compared only where the robot is bent (the 0 kPa state is straight)
    assert theta["value"] == pytest.approx(5.0, abs=1e-9)
    assert row["value"] == pytest.approx(3.0, abs=1e-9)
    assert row["details"]["alpha_rmse_deg"] == pytest.approx(3.0, abs=1e-9)
    # the 70 kPa state lies outside the law's range: excluded and counted, not compared
    assert row["details"]["states"] == 5 and row["details"]["states_outside_law"] == 1
    assert row["details"]["theta_max_abs_diff_deg"] == pytest.approx(5.0, abs=1e-9)
    assert "P in [0, 40] kPa" in row["valid_range"]
    (tmp_path / "far").mkdir()
    far = fea_vs_model.checks(_robot_results(tmp_path / "far", 25.0, "far"))
    outcome = run_check(next(c for c in far if "far" in c.name))
    assert outcome.status == "failed" and outcome.value == pytest.approx(25.0)


def test_fea_vs_model_reads_a_fea_run_summary(tmp_path):
    # a robot run's summary.json: groups from the cavity names, attitude from platform_moving;
    # the attitude is the model's own at those pressures plus 4 deg, so the difference is 4
    levels = [(10.0, 10.0, 0.0), (20.0, 20.0, 0.0)]
    r = chain.forward(np.array(levels) / KPA_PER_MPA)
    steps = [{"pressure_kpa": {f"cavity_E{i}_L{j}": p[i - 1] for i in (1, 2) for j in (1, 2, 3)},
              "rigid_bodies": {"platform_moving": {"alpha_deg": float(np.degrees(a)) + 4.0,
                                                   "theta_deg": float(np.degrees(t))}}}
             for p, a, t in zip(levels, r.alpha_rad, r.theta_rad, strict=True)]
    run = tmp_path / "r2"
    run.mkdir()
    (run / "summary.json").write_text(json.dumps(
        {"case": "validation/cases/robot_two_groups.toml", "status": "converged",
         "steps": steps}))
    (tmp_path / "fae").mkdir()  # a summary of a case without the platform: not a result
    (tmp_path / "fae" / "summary.json").write_text(json.dumps(
        {"case": "fae_3d.toml", "steps": [{"pressure_kpa": {"cavity_L1": 45.0},
                                           "rigid_bodies": {"platform_top": {}}}]}))
    checks = fea_vs_model.checks(tmp_path)
    assert [c.name for c in checks] == ["fea-vs-model.robot.robot_two_groups.alpha",
                                        "fea-vs-model.robot.robot_two_groups.theta"]
    alpha, theta = (run_check(c) for c in checks)
    assert alpha.passed and alpha.value == pytest.approx(4.0, abs=1e-9)
    assert alpha.details["states"] == 2
    assert theta.value == pytest.approx(0.0, abs=1e-9)


def test_full_solves_the_shipped_robot_cases_through_the_cache(tmp_path, monkeypatch):
    """--full's robot checks read the shipped case's result from the verify cache (here a
    run written there beforehand: the model's attitude plus 6 deg, so the difference is 6);
    the quick level does not have them."""
    from validation.report import fea_source

    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    levels = [(10.0, 0.0, 0.0), (20.0, 0.0, 0.0), (30.0, 0.0, 0.0)]
    r = chain.forward(np.array(levels) / KPA_PER_MPA)
    steps = [{"pressure_kpa": {f"cavity_E1_L{j}": p[0] for j in (1, 2, 3)},
              "rigid_bodies": {"platform_moving": {"alpha_deg": float(np.degrees(a)) + 6.0,
                                                   "theta_deg": float(np.degrees(t))}}}
             for p, a, t in zip(levels, r.alpha_rad, r.theta_rad, strict=True)]
    case = fea_source.shipped_case("robot_one_group")
    folder, _ = fea_source.load_cached(case, fea_vs_model.verify_cache())
    folder.mkdir(parents=True)
    (folder / fea_source.MARKER).write_text(json.dumps(
        {"summary": {"case": str(case.path), "converged": True, "steps": steps}}))
    checks = {c.name: c for c in fea_vs_model.checks()}
    alpha = checks["fea-vs-model.robot.robot_one_group.3d.alpha"]
    assert alpha.level == "full"
    assert alpha.name not in {c.name for c in select(list(checks.values()), "quick")}
    outcome = run_check(alpha)
    assert outcome.passed and outcome.value == pytest.approx(6.0, abs=1e-9)
    assert outcome.details["states"] == 3
    theta = run_check(checks["fea-vs-model.robot.robot_one_group.3d.theta"])
    assert theta.value == pytest.approx(0.0, abs=1e-9)


@pytest.mark.timeout(300)
def test_quick_run_end_to_end_in_a_subprocess():
    """The acceptance command: ``pasoro verify --quick --json`` exits 0 with >= 25 checks."""
    proc = subprocess.run([sys.executable, "-m", "validation.cli", "verify", "--quick", "--json"],
                          capture_output=True, text=True, timeout=300)
    out = json.loads(proc.stdout)
    failed = [r for r in out["checks"] if r["status"] in ("failed", "error")]
    assert proc.returncode == 0, failed
    assert out["total"] >= 25 and out["passed"] >= 25 and out["failed"] == 0
    assert out["passed"] + out["skipped"] == out["total"]


def test_material_checks_see_wrong_or_unstable_coefficients(monkeypatch):
    from validation.verify import fea_adapter, materials

    name = "ecoflex-00-30"
    real = fea_adapter.refit_shipped_curve(name)
    assert all(run_check(c).passed for c in (materials.r2_check(name),
                                             materials.least_squares_check(name),
                                             materials.drucker_check(name)))
    off = dataclasses.replace(real, library=(real.library[0] * 1.1, *real.library[1:]))
    monkeypatch.setattr(fea_adapter, "refit_shipped_curve", lambda _name: off)
    assert run_check(materials.least_squares_check(name)).status == "failed"
    unstable = dataclasses.replace(real, library=(0.1, -0.01, 0.0))  # softening C20 < 0
    monkeypatch.setattr(fea_adapter, "refit_shipped_curve", lambda _name: unstable)
    drucker = run_check(materials.drucker_check(name))
    assert drucker.status == "failed" and drucker.value < 0


def test_rig_checks_name_a_simulator_that_does_not_start(monkeypatch):
    """A simulator that exits at once is an error outcome naming it and what it printed."""
    from hardware.simulator import process
    from validation.verify import rig_loop

    monkeypatch.setattr(process, "serve_command", lambda spec: [
        sys.executable, "-c", "import sys; sys.exit('simulator: no pty on this machine')"])
    rig_loop.step_run.cache_clear()
    try:
        outcome = run_check(rig_loop.pressures_check())
    finally:
        rig_loop.step_run.cache_clear()
    assert outcome.status == "error"
    assert "SimulatorStartError: the rig-loop checks' simulator (python -m " \
        "hardware.simulator.serve, pid " in outcome.message
    assert "exited with code 1" in outcome.message
    assert "it printed last: simulator: no pty on this machine" in outcome.message
