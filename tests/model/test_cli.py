"""``pasoro model ...``: JSON contract, values, bad input (in-process and one subprocess)."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import pytest

from validation.cli import run

E40 = 2.1458 * 40 - 0.0161 * 40**2  # the law at 40 kPa, by hand


def run_json(capsys, *argv: str) -> dict:
    code = run(["model", *argv, "--json"])
    out = capsys.readouterr().out
    assert code == 0, out
    return json.loads(out)


def test_forward(capsys):
    out = run_json(capsys, "forward", "--pressures-kpa", "40,0,0")
    for key in ("lengths_mm", "theta_deg", "alpha_deg", "length_mm", "position_mm", "rotation"):
        assert key in out
    assert out["lengths_mm"] == pytest.approx([75 + E40, 75.0, 75.0])
    assert out["alpha_deg"] == pytest.approx(math.degrees(2 * E40 / (3 * 38)))
    assert out["theta_deg"] == pytest.approx(-60.0)
    assert len(out["rotation"]) == 3 and len(out["position_mm"]) == 3


def test_attitude_and_lengths_round_trip(capsys):
    out = run_json(capsys, "lengths", "--theta-deg", "30", "--alpha-deg", "40", "--length-mm",
                   "100", "--radius-mm", "38")
    lengths = out["lengths_mm"]
    # Eq. (1): L3 = L - R alpha cos(theta).
    assert lengths[2] == pytest.approx(100 - 38 * math.radians(40) * math.cos(math.radians(30)))
    back = run_json(capsys, "attitude", "--lengths-mm", ",".join(map(str, lengths)),
                    "--radius-mm", "38")
    assert (back["theta_deg"], back["alpha_deg"], back["length_mm"]) == pytest.approx(
        (30.0, 40.0, 100.0))
    # A small radius is fine for pure kinematics (no FAE diameter involved): alpha ~ 1/R.
    small = run_json(capsys, "attitude", "--lengths-mm", ",".join(map(str, lengths)),
                     "--radius-mm", "3.8")
    assert small["alpha_deg"] == pytest.approx(400.0)


def test_inverse_feasible_and_not(capsys):
    out = run_json(capsys, "inverse", "--theta-deg", "-60", "--alpha-deg",
                   str(math.degrees(2 * E40 / (3 * 38))), "--length-mm", str(75 + E40 / 3))
    assert out["feasible"] is True and out["reasons"] == []
    assert out["pressures_kpa"] == pytest.approx([40.0, 0.0, 0.0], abs=1e-9)
    out = run_json(capsys, "inverse", "--theta-deg", "0", "--alpha-deg", "60", "--length-mm",
                   "80")
    assert out["feasible"] is False and out["pressures_kpa"][2] is None
    assert out["reasons"][0].startswith("group 3 needs negative elongation")
    out = run_json(capsys, "inverse", "--position-mm", "0,0,100")
    # Straight up to z = 100 mm: every FAE extends by 25 mm; root of the law by hand.
    p25 = (2.1458 - math.sqrt(2.1458**2 - 4 * 0.0161 * 25)) / (2 * 0.0161)
    assert out["pressures_kpa"] == pytest.approx([p25] * 3, rel=1e-12)
    assert out["feasible"] is True


def test_force_both_directions(capsys):
    out = run_json(capsys, "force", "--alpha-deg", "30", "--increments-kpa", "10,10,0")
    assert out["force_n"] == pytest.approx(0.02 * math.pi * 30**2 / 4 * math.cos(math.pi / 6))
    # Default L: FAE 3 (inside of the bend at theta = 0) un-pressurized, 1 and 2 equal.
    assert out["base_pressures_kpa"][2] == pytest.approx(0.0, abs=1e-9)
    assert out["base_pressures_kpa"][0] == pytest.approx(out["base_pressures_kpa"][1])
    assert out["total_pressures_kpa"] == pytest.approx(
        [out["base_pressures_kpa"][0] + 10, out["base_pressures_kpa"][1] + 10, 0.0])
    assert out["base_feasible"] is True and out["total_in_law_range"] is True
    back = run_json(capsys, "force", "--alpha-deg", "30", "--force-n", str(out["force_n"]),
                    "--moment-nmm", str(out["moment_nmm"]))
    assert back["increments_kpa"] == pytest.approx([10.0, 10.0, 0.0], abs=1e-9)


def test_law_evaluate_invert_fit(capsys, tmp_path):
    assert run_json(capsys, "law", "--pressure-kpa", "40")["elongation_mm"] == pytest.approx(E40)
    assert run_json(capsys, "law", "--elongation-mm", str(E40))["pressure_kpa"] == (
        pytest.approx(40.0))
    csv = tmp_path / "law.csv"
    csv.write_text("pressure_kpa,elongation_mm\n" + "".join(
        f"{p},{1.5 * p - 0.01 * p * p}\n" for p in range(0, 50, 5)))
    out = run_json(capsys, "law", "--csv", str(csv), "--degree", "2")
    assert out["coefficients_mm"] == pytest.approx([0.0, 1.5, -0.01], abs=1e-9)
    assert out["r_squared"] == pytest.approx(1.0) and out["points"] == 10


def test_forward_with_a_fitted_law(capsys, tmp_path):
    csv = tmp_path / "rig.csv"
    # dL = 1.95 P - 0.015 P^2 exactly on these points.
    csv.write_text("pressure_kpa,elongation_mm\n0,0\n10,18\n20,33\n30,45\n40,54\n")
    out = run_json(capsys, "forward", "--pressures-kpa", "40,0,0", "--law-csv", str(csv))
    assert out["elongations_mm"] == pytest.approx([54.0, 0.0, 0.0], abs=1e-9)
    assert run(["model", "forward", "--pressures-kpa", "50,0,0", "--law-csv", str(csv)]) == 2
    assert "must be in [0, 40.00] kPa" in capsys.readouterr().err


def test_workspace_png(capsys, tmp_path):
    out = run_json(capsys, "workspace", "--samples", "4", "--png", str(tmp_path / "w.png"))
    assert out["samples"] == 64 and (tmp_path / "w.png").stat().st_size > 0


def test_bench_small(capsys):
    out = run_json(capsys, "bench", "--size", "10000")
    assert out["forward"]["poses"] == 10000 and out["forward"]["speedup_vs_loop"] > 1
    assert out["round_trip_max_error_kpa"] < 1e-6


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["forward", "--pressures-kpa", "40,0"], "--pressures-kpa = '40,0' is not allowed"),
        (["forward", "--pressures-kpa", "40,0,0,1"], "need exactly 3 finite"),
        (["forward", "--pressures-kpa", "nan,0,0"], "--pressures-kpa = 'nan,0,0'"),
        (["forward", "--pressures-kpa", "40,x,0"], "need exactly 3 finite"),
        (["forward", "--pressures-kpa", "70,0,0"],
         "--pressures-kpa = 70 kPa is not allowed: must be in [0, 66.64] kPa"),
        (["forward", "--pressures-kpa", "40,0,0", "--radius-mm", "-38"],
         "--radius-mm = -38.0 is not allowed"),
        (["forward", "--pressures-kpa", "40,0,0", "--radius-mm", "nan"], "--radius-mm = nan"),
        (["attitude", "--lengths-mm", "90,90,-1"], "--lengths-mm = '90,90,-1'"),
        (["lengths", "--theta-deg", "0", "--alpha-deg", "-5", "--length-mm", "90"],
         "--alpha-deg = -5.0 is not allowed"),
        (["inverse", "--theta-deg", "0", "--alpha-deg", "10"], "--length-mm missing"),
        (["inverse", "--position-mm", "0,0,-1"], "--position-mm = '0,0,-1' is not allowed"),
        (["force", "--alpha-deg", "90", "--force-n", "5"], "--alpha-deg = 90.0 is not allowed"),
        (["force", "--alpha-deg", "30"], "--increments-kpa or --force-n missing"),
        (["law", "--pressure-kpa", "80"], "--pressure-kpa = 80 kPa is not allowed"),
        (["law", "--elongation-mm", "100"], "--elongation-mm = 100 is not allowed"),
        (["law", "--csv", "/nonexistent.csv"], "--csv = '/nonexistent.csv'"),
        (["workspace", "--samples", "1"], "--samples = 1 is not allowed"),
        (["workspace", "--png", "/nonexistent/w.png"], "--png = '/nonexistent/w.png'"),
        (["bench", "--size", "5"], "--size = 5 is not allowed"),
    ],
)
def test_bad_input_is_one_line_exit_2(capsys, argv, message):
    assert run(["model", *argv, "--json"]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    assert captured.err.count("\n") == 1 and message in captured.err, captured.err
    assert "Traceback" not in captured.err


def test_real_subprocess_json_and_error():
    cmd = [sys.executable, "-m", "validation.cli", "model"]
    ok = subprocess.run([*cmd, "forward", "--pressures-kpa", "40,0,0", "--json"],
                        capture_output=True, text=True, timeout=60)
    assert ok.returncode == 0, ok.stderr
    assert json.loads(ok.stdout)["alpha_deg"] == pytest.approx(math.degrees(2 * E40 / 114))
    bad = subprocess.run([*cmd, "forward", "--pressures-kpa", "1,2", "--json"],
                         capture_output=True, text=True, timeout=60)
    assert bad.returncode == 2 and bad.stdout == "" and bad.stderr.count("\n") == 1
