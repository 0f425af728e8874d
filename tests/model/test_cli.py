"""``pasoro model ...``: JSON contract, values, bad input (in-process and one subprocess)."""

from __future__ import annotations

import argparse
import json
import math
import re
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from model import workspace
from validation.cli import run
from validation.cli.model import register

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
    import matplotlib.image

    out = run_json(capsys, "workspace", "--samples", "4", "--png", str(tmp_path / "w.png"))
    assert out["samples"] == 64 and out["plotted_samples"] == 64
    image = matplotlib.image.imread(tmp_path / "w.png")[..., :3]
    assert image.shape == (550, 1210, 3)  # figsize (11, 5) at 110 dpi
    background = image[0, 0]
    assert np.allclose(background, 1.0)  # white figure
    drawn = np.abs(image - background).max(axis=-1) > 0.1
    assert drawn.mean() > 0.05  # axes, labels, points, colour bars
    # Coloured (not grey) pixels: the viridis / plasma scatter points and colour bars.
    coloured = (image.max(axis=-1) - image.min(axis=-1)) > 0.3
    assert coloured.sum() > 2000
    # ... in both halves of the figure (3D positions left, polar map right).
    assert coloured[:, :605].sum() > 500 and coloured[:, 605:].sum() > 500


def test_workspace_large_grid_shows_progress_and_subsamples_the_plot(capsys, tmp_path):
    n = 50  # 125,000 samples >= the progress threshold, still ~0.1 s
    out = run_json(capsys, "workspace", "--samples", str(n), "--png", str(tmp_path / "w.png"))
    assert out["samples"] == n**3
    assert out["plotted_samples"] == workspace.MAX_PLOT_POINTS < n**3
    run(["model", "workspace", "--samples", str(n), "--json"])
    captured = capsys.readouterr()
    assert json.loads(captured.out)["samples"] == n**3  # stdout stays one JSON object
    assert f"{n**3}/{n**3}" in captured.err and "samples/s" in captured.err


def test_bench_small(capsys):
    out = run_json(capsys, "bench", "--size", "10000")
    assert out["round_trip_max_error_kpa"] < 1e-6
    for chain in ("forward", "inverse"):
        r = out[chain]
        assert r["poses"] == 10000 and r["loop_poses"] == 2000
        assert r["seconds"] > 0 and r["loop_seconds"] > 0
        assert r["poses_per_s"] > 0 and r["loop_poses_per_s"] > 0
        # Rates and ratio are the measured times' quotients, not stored constants.
        assert r["poses_per_s"] == pytest.approx(r["poses"] / r["seconds"], rel=1e-12)
        assert r["loop_poses_per_s"] == pytest.approx(r["loop_poses"] / r["loop_seconds"],
                                                      rel=1e-12)
        ratio = (r["poses"] / r["seconds"]) / (r["loop_poses"] / r["loop_seconds"])
        assert r["speedup_vs_loop"] == pytest.approx(ratio, rel=1e-12)
        assert ratio > 1  # vectorized beats the loop even at 10,000 poses


def _model_parsers() -> dict[str, argparse.ArgumentParser]:
    parser = argparse.ArgumentParser()
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--json", action="store_true")
    group = parser.add_subparsers()
    register(group, common)
    return dict(group.choices)


#: Unit a flag's name ends with -> what its help text must say.
_UNIT_WORDS = {"_mm": "mm", "_kpa": "kPa", "_deg": "deg", "_n": "N", "_nmm": "N*mm"}


def test_help_texts_state_units(capsys):
    checked = 0
    for name, parser in _model_parsers().items():
        for action in parser._actions:
            suffix = next((s for s in sorted(_UNIT_WORDS, key=len, reverse=True)
                           if action.dest.endswith(s)), None)
            if suffix is None:
                continue
            assert re.search(rf"\b{re.escape(_UNIT_WORDS[suffix])}\b", action.help or ""), (
                f"pasoro model {name} {action.option_strings}: help {action.help!r} has no unit")
            checked += 1
    assert checked >= 20
    # The rendered --help of the three main commands names all three user units.
    for command in ("forward", "inverse", "force"):
        assert run(["model", command, "--help"]) == 0
        text = capsys.readouterr().out
        assert all(unit in text for unit in ("mm", "kPa", "deg")), (command, text)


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
        (["workspace", "--samples", "100000"],
         "--samples = 100000 is not allowed: integer in [2, 201]"),
        (["force", "--alpha-deg", "30", "--increments-kpa", "10,10,0", "--length-mm", "10"],
         "--length-mm = 10 with --alpha-deg = 30, --theta-deg = 0 and --radius-mm = 38 is not "
         "allowed: the shortest FAE would have length <= 0 (eqs. (1)-(3)); need --length-mm > "
         "19.8968 mm"),
        (["force", "--alpha-deg", "30", "--force-n", "5", "--length-mm", "19.8"],
         "--length-mm = 19.8 with --alpha-deg = 30"),
        (["forward", "--pressures-kpa", "40,0,0", "--radius-mm", "10"],
         "--radius-mm = 10 is not allowed: neighbouring FAEs of the default diameter D = 30 mm "
         "would overlap; need --radius-mm > D / sqrt(3) = 17.32 mm"),
        (["force", "--alpha-deg", "30", "--increments-kpa", "1,1,1", "--radius-mm", "20",
          "--diameter-mm", "35"],
         "--radius-mm = 20 with --diameter-mm = 35 is not allowed: neighbouring FAEs would "
         "overlap; need --diameter-mm < sqrt(3) * --radius-mm = 34.64 mm"),
        (["forward", "--pressures-kpa", "40,0,0", "--law-degree", "3"],
         "--law-degree = 3 is not allowed without --law-csv"),
        (["inverse", "--position-mm", "1e308,0,1"],
         "--position-mm = '1e308,0,1' is not allowed: outside the reachable workspace; need "
         "distance from the base centre <= 146.498 mm"),
        (["inverse", "--position-mm", "0,0,146.6"], "angle from the z axis <= 35.93 deg"),
        (["inverse", "--position-mm", "50,0,-1"], "--position-mm = '50,0,-1' is not allowed"),
        (["inverse", "--theta-deg", "1e308", "--alpha-deg", "10", "--length-mm", "100"],
         "--theta-deg = 1e+308 is not allowed: must be finite, in [-360, 360] deg"),
        (["inverse", "--theta-deg", "0", "--alpha-deg", "10", "--length-mm", "1e308"],
         "--length-mm = 1e+308 is not allowed: must be finite, in [0.001, 10000] mm"),
        (["attitude", "--lengths-mm", "1e308,1e-308,1e308"],
         "--lengths-mm = '1e308,1e-308,1e308' is not allowed: each must be in [0.001, 10000] mm"),
        (["lengths", "--theta-deg", "0", "--alpha-deg", "9", "--length-mm", "9", "--radius-mm",
          "1e300"], "--radius-mm = 1e+300 is not allowed"),
        (["force", "--alpha-deg", "30", "--increments-kpa", "1e308,0,0"],
         "--increments-kpa = '1e308,0,0' is not allowed: each must be in [-10000, 10000] kPa"),
        (["force", "--alpha-deg", "30", "--force-n", "1e308"],
         "--force-n = 1e+308 is not allowed: must be finite, in [-1e+06, 1e+06] N"),
        (["force", "--alpha-deg", "30", "--force-n", "1", "--moment-nmm", "-1e308"],
         "--moment-nmm = -1e+308 is not allowed"),
        (["forward", "--pressures-kpa", "10,0,0", "--rest-length-mm", "1e308"],
         "--rest-length-mm = 1e+308 is not allowed"),
    ],
)
@pytest.mark.filterwarnings("error")  # no overflow RuntimeWarning on the way to the error
def test_bad_input_is_one_line_exit_2(capsys, argv, message):
    assert run(["model", *argv, "--json"]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    assert captured.err.count("\n") == 1 and message in captured.err, captured.err
    assert "Traceback" not in captured.err
    for field in ("length_mm =", "alpha_rad", "fae_diameter_mm", "radius_mm ="):
        assert field not in captured.err.replace("--", "  "), captured.err  # flags, not fields


def test_real_subprocess_json_and_error():
    cmd = [sys.executable, "-m", "validation.cli", "model"]
    ok = subprocess.run([*cmd, "forward", "--pressures-kpa", "40,0,0", "--json"],
                        capture_output=True, text=True, timeout=60)
    assert ok.returncode == 0, ok.stderr
    assert json.loads(ok.stdout)["alpha_deg"] == pytest.approx(math.degrees(2 * E40 / 114))
    bad = subprocess.run([*cmd, "forward", "--pressures-kpa", "1,2", "--json"],
                         capture_output=True, text=True, timeout=60)
    assert bad.returncode == 2 and bad.stdout == "" and bad.stderr.count("\n") == 1


_flag_settings = settings(deadline=None, max_examples=40,
                          suppress_health_check=[HealthCheck.function_scoped_fixture])


@_flag_settings
@given(st.one_of(
    st.lists(st.floats(0, 60), min_size=0, max_size=6).filter(lambda v: len(v) != 3)
    .map(lambda v: ",".join(map(repr, v))),
    st.tuples(st.floats(0, 60), st.sampled_from(["nan", "inf", "-inf", "x", ""]))
    .map(lambda t: f"{t[0]!r},{t[1]},0"),
    st.one_of(st.floats(-1e300, -1e-6), st.floats(66.65, 1e300)).map(lambda p: f"{p!r},0,0"),
))
def test_bad_pressures_flag_from_strategies(capsys, text):
    assert run(["model", "forward", "--pressures-kpa", text, "--json"]) == 2
    captured = capsys.readouterr()
    assert captured.out == "" and captured.err.count("\n") == 1
    assert "--pressures-kpa = " in captured.err and "is not allowed" in captured.err
    assert "Traceback" not in captured.err


@_flag_settings
@given(st.sampled_from(["--radius-mm", "--rest-length-mm"]),
       st.one_of(st.floats(-1e300, 1e-4), st.floats(1.00001e4, 1e300)))
def test_bad_length_flags_from_strategies(capsys, flag, value):
    assert run(["model", "forward", "--pressures-kpa", "10,0,0", flag, repr(value), "--json"]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"pasoro: error: {flag} = ") and "[0.001, 10000] mm" in err, err


@pytest.mark.parametrize("direction", [["--increments-kpa", "10,10,0"], ["--force-n", "5"]])
@pytest.mark.parametrize("alpha", ["90", "95", "179"])
def test_force_refuses_the_same_bend_in_both_directions(capsys, direction, alpha):
    # Issue 9 item 4: one range (model.statics.ALPHA_RANGE_RAD) serves both directions.
    assert run(["model", "force", "--alpha-deg", alpha, *direction, "--json"]) == 2
    err = capsys.readouterr().err
    assert f"--alpha-deg = {float(alpha)!r} is not allowed: must be finite, in [0, 90) deg" in err


def test_statics_core_refuses_a_bend_beyond_90_deg_for_increments():
    from model import statics

    with pytest.raises(ValueError, match=r"alpha_rad = 1.65806 rad is not allowed: must be in "
                                         r"\[0, 1.5708\) rad"):
        statics.load_for_increments(0.0, math.radians(95), 150.0, [0.01, 0.01, 0.0])
