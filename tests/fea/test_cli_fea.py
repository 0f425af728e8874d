"""``pasoro fea run`` / ``pasoro fea bench``: in-process and one real subprocess."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

import fea
from validation.cli import run

EXAMPLE = Path(fea.__file__).parent / "examples" / "thick_cylinder.toml"


def _coarse_case(tmp_path: Path, **load) -> Path:
    text = EXAMPLE.read_text().replace("size_mm = 1.0", "size_mm = 2.0")
    text = text.replace("steps = 10", f"steps = {load.get('steps', 3)}")
    path = tmp_path / "case.toml"
    path.write_text(text)
    assert tomllib.loads(text)["mesh"]["size_mm"] == 2.0
    return path


def test_run_json_in_process(tmp_path, capsys):
    case = _coarse_case(tmp_path)
    code = run(["fea", "run", str(case), "--out", str(tmp_path / "out"), "--json",
                "--no-progress"])
    out = capsys.readouterr().out
    assert code == 0
    result = json.loads(out)
    for key in ("dofs", "linear_solver", "wall_s", "steps", "converged", "message", "files",
                "error_vs_closed_form"):
        assert key in result
    last = result["steps"][-1]
    assert set(last) >= {"pressure_kpa", "inner_radius_mm", "newton_iterations"}
    assert last["pressure_kpa"]["inner"] == pytest.approx(9.53)
    assert result["error_vs_closed_form"]["rel_error_of_stretch_minus_1"] < 1e-2
    assert all(Path(f).is_file() for f in result["files"])


def test_bad_case_is_one_line_exit_2(tmp_path, capsys):
    case = tmp_path / "bad.toml"
    case.write_text(EXAMPLE.read_text().replace("c10_mpa = 0.011", "c10_mpa = -1"))
    code = run(["fea", "run", str(case), "--out", str(tmp_path / "o"), "--json"])
    err = capsys.readouterr().err
    assert code == 2
    assert err.strip().count("\n") == 0
    assert "material.c10_mpa = -1 is not allowed: must be > 0" in err
    assert not (tmp_path / "o").exists()  # rejected before any work


def test_failed_solve_exit_1_with_json(tmp_path, capsys):
    case = _coarse_case(tmp_path, steps=2)
    case.write_text(case.read_text() + "\n[solver]\nmax_newton_iterations = 1\n")
    code = run(["fea", "run", str(case), "--out", str(tmp_path / "o"), "--json",
                "--no-progress"])
    result = json.loads(capsys.readouterr().out)
    assert code == 1
    assert result["converged"] is False and "Newton" in result["message"]


def test_subprocess_prints_exactly_one_json_object(tmp_path):
    case = _coarse_case(tmp_path, steps=2)
    env = {**os.environ, "MPLBACKEND": "Agg"}
    script = Path(sys.executable).parent / "pasoro"  # the installed console script
    proc = subprocess.run(
        [str(script), "fea", "run", str(case), "--out", str(tmp_path / "out"), "--json"],
        capture_output=True, text=True, env=env, timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    result = json.loads(proc.stdout)  # the whole of stdout is one JSON object
    assert result["dofs"] > 0 and result["steps"][-1]["inner_radius_mm"] > 5.0
    assert "solve" in proc.stderr  # the progress bar goes to stderr


def test_help_lists_commands(capsys):
    assert run(["fea", "--help"]) == 0
    out = capsys.readouterr().out
    for command in ("run", "bench", "fit-material"):
        assert command in out


def test_mesh_case_with_subdomains_and_supports(tmp_path, capsys):
    # a tagged gmsh file as geometry/ writes them: silicone + coil boxes, base fixed, a small
    # follower pressure on cavity_L1 (the y = 1 face of the silicone box, 1 mm^2): the base
    # reaction balances the pressure resultant p * area (small strain: area ~ 1 mm^2)
    from tests.fea.test_mesh_io import _two_boxes

    _two_boxes(tmp_path / "boxes.msh")
    case = tmp_path / "mesh_case.toml"
    case.write_text(
        """
[geometry]
kind = "mesh"
file = "boxes.msh"
[material]
name = "ecoflex_00-30"
[material.subdomain.coil]
model = "linear_elastic"
youngs_modulus_mpa = 200000.0
poisson_ratio = 0.3
[[load.cavity]]
boundary = "cavity_L1"
pressure_kpa = 0.2
[[constraint]]
boundary = "base"
"""
    )
    code = run(["fea", "run", str(case), "--out", str(tmp_path / "o"), "--json",
                "--no-progress"])
    result = json.loads(capsys.readouterr().out)
    assert code == 0, result["message"]
    force = result["steps"][-1]["reactions"]["base"]
    assert force[1] == pytest.approx(0.2e-3 * 1.0, rel=0.03)
    assert abs(force[0]) < 0.02 * abs(force[1])  # the deformed face tilts a little

    case.write_text(case.read_text().replace('boundary = "base"', 'boundary = "bottom"'))
    code = run(["fea", "run", str(case), "--out", str(tmp_path / "o2"), "--json"])
    assert code == 2
    assert "constraint[0].boundary = 'bottom' is not allowed" in capsys.readouterr().err
