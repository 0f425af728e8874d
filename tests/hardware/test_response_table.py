"""The shipped example response table and its generator (``hardware.simulator.make_table``)."""

from __future__ import annotations

import csv
import json
import math
import subprocess
import sys

import pytest

from hardware.simulator.make_table import (
    EXAMPLE_TABLE,
    HEADER,
    main,
    model_rows,
    pressure_levels,
    write_response_table,
)
from hardware.simulator.response import ModelResponse, TableResponse

#: model/parameters.py: dL(P) = 2.1458 P - 0.0161 P^2 (mm, kPa), pitch radius R = 38 mm, rest
#: length 75 mm. One group at P: alpha = 2 dL / (3 R), central length 75 + dL / 3.
R_MM, REST_MM = 38.0, 75.0


def _dl(p_kpa: float) -> float:
    return 2.1458 * p_kpa - 0.0161 * p_kpa**2


def test_example_table_has_the_simulator_header_and_the_closed_form_values():
    with EXAMPLE_TABLE.open(newline="") as fh:
        reader = csv.DictReader(fh)
        assert tuple(reader.fieldnames) == HEADER == (
            "p0_kpa", "p1_kpa", "p2_kpa", "alpha_deg", "theta_deg", "length_mm",
            "f0_n", "f1_n", "f2_n")
        rows = {(float(r["p0_kpa"]), float(r["p1_kpa"]), float(r["p2_kpa"])): r
                for r in reader}
    assert len(rows) == 5**3  # 0, 15, 30, 45, 60 kPa on each group
    one = rows[(30.0, 0.0, 0.0)]
    assert float(one["alpha_deg"]) == pytest.approx(
        math.degrees(2 * _dl(30) / (3 * R_MM)), abs=1e-5)
    assert float(one["length_mm"]) == pytest.approx(REST_MM + _dl(30) / 3, abs=1e-5)
    equal = rows[(45.0, 45.0, 45.0)]  # equal pressures: straight, elongated by dL
    assert float(equal["alpha_deg"]) == pytest.approx(0.0, abs=1e-9)
    assert float(equal["length_mm"]) == pytest.approx(REST_MM + _dl(45), abs=1e-5)
    assert all(float(r[f]) == 0.0 for r in rows.values() for f in ("f0_n", "f1_n", "f2_n"))


def test_example_table_is_what_make_table_writes(tmp_path):
    out = tmp_path / "t.csv"
    proc = subprocess.run([sys.executable, "-m", "hardware.simulator.make_table", "--out",
                           str(out)], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    assert out.read_text() == EXAMPLE_TABLE.read_text()  # the shipped file is up to date


def test_simulator_loads_the_example_table_and_matches_the_model_on_the_grid():
    table = TableResponse.from_csv(EXAMPLE_TABLE)
    model = ModelResponse()
    for p in [(30.0, 0.0, 0.0), (15.0, 45.0, 0.0), (60.0, 30.0, 15.0)]:  # grid nodes
        t, m = table.evaluate(p), model.evaluate(p)
        assert t.alpha_rad == pytest.approx(m.alpha_rad, abs=1e-7)
        assert t.theta_rad == pytest.approx(m.theta_rad, abs=1e-6)
        assert t.length_mm == pytest.approx(m.length_mm, abs=1e-5)
        assert t.forces_n == (0.0, 0.0, 0.0)
    # between nodes: linear interpolation of a smooth response, close to the model
    between = table.evaluate((22.0, 7.0, 0.0))
    assert math.degrees(between.alpha_rad) == pytest.approx(
        math.degrees(model.evaluate((22.0, 7.0, 0.0)).alpha_rad), abs=2.0)


def test_simulate_serves_the_example_table(tmp_path, capsys):
    from validation import cli

    code = cli.run(["rig", "simulate", "--port-file", str(tmp_path / "port.txt"),
                    "--response-table", str(EXAMPLE_TABLE), "--rate-hz", "200",
                    "--duration-s", "0.2", "--json"])
    summary = json.loads(capsys.readouterr().out)
    # 200 Hz for 0.2 s of serving is 40 sample slots: each is sent (late slots caught up to
    # 250 ms) or counted as an overrun, however loaded the machine is
    assert code == 0
    assert summary["response"] == str(EXAMPLE_TABLE) and summary["frames_sent"] >= 1
    assert summary["frames_sent"] + summary["sample_overruns"] >= 39


def test_bad_grid_and_rows_are_refused_with_the_parameter(tmp_path, capsys):
    assert pressure_levels(60, 25) == [0, 25, 50, 60]
    with pytest.raises(ValueError, match="--step-kpa = 0 is not allowed"):
        pressure_levels(60, 0)
    with pytest.raises(ValueError, match=r"valid up to 66\.64 kPa"):
        model_rows([0.0, 80.0])
    with pytest.raises(ValueError, match="0 <= alpha_deg < 90"):
        write_response_table(tmp_path / "x.csv", [(0, 0, 0, 95, 0, 75, 0, 0, 0)])
    assert main(["--out", str(tmp_path / "y.csv"), "--max-kpa", "-1"]) == 2
    assert "--max-kpa = -1.0 is not allowed" in capsys.readouterr().err
