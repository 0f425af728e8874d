"""Issue 9's fea reproductions: impossible states, paths and files refused before work,
cheap or skipped pictures, the README's example inputs shipped."""

from __future__ import annotations

import json
import tomllib
from pathlib import Path

import numpy as np
import pytest

import fea
from fea import Fixed, Job, Pressure, Problem, solve
from fea.materials import YeohMaterial
from fea.materials.homogeneous import nominal_stress
from tests.fea._core_meshes import ring_region
from validation.cli import run
from validation.cli.fea import case_from_dict
from validation.fea_run import run_case

EXAMPLES = Path(fea.__file__).parent / "examples"
CYLINDER = EXAMPLES / "thick_cylinder.toml"


def _cylinder_text(**replace: str) -> str:
    text = CYLINDER.read_text().replace("size_mm = 1.0", "size_mm = 2.0")
    for old, new in replace.items():
        text = text.replace(old, new)
    return text


# -- item 1: a collapsed cavity under inflation is a failure, not a result ------------------
def test_huge_pressure_exits_1_naming_the_unphysical_state(tmp_path, capsys):
    """1e7 kPa on the thick cylinder: the solver used to 'converge' onto a collapsed cavity
    (inner stretch 6e-5, cavity area 20 -> 1e-7 mm^2 under inflation)."""
    case = tmp_path / "huge.toml"
    case.write_text(_cylinder_text(**{"cavity_pressure_kpa = 9.53": "cavity_pressure_kpa = 1e7"}))
    code = run(["fea", "run", str(case), "--out", str(tmp_path / "o"), "--json",
                "--no-progress"])
    result = json.loads(capsys.readouterr().out)
    assert code == 1
    assert result["converged"] is False and result["status"] == "failed"
    assert "unphysical state: the cavities shrank under inflation" in result["message"]
    # the last physical state is what is kept: no step at all reached one here
    for row in result["steps"]:
        assert row["inner_stretch"] > 1.0
    summary = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert summary["message"] == result["message"]


def test_det_f_outside_the_job_range_fails_the_step():
    """A compressible ring (K = 0.1 MPa) inflated to J ~ 1.2 near the cavity: admissible
    with the default range, a failure (naming the range) with [0.99, 1.01]."""
    region = ring_region(5.0, 10.0, 2, 4, "plane_strain")
    problem = Problem(region, {"*": YeohMaterial(0.011, 0.0002, bulk_modulus_mpa=0.1)},
                      [Fixed("x0", (0,)), Fixed("y0", (1,))], [Pressure("inner", 0.006)])
    assert solve(problem, Job(steps=2)).converged
    sol = solve(problem, Job(steps=2, det_f_range=(0.99, 1.01)))
    assert not sol.converged
    assert "outside the admissible range [0.99, 1.01]" in sol.message
    assert all(step.load_factor < 1.0 for step in sol.steps)


# -- items 18/19: inputs and outputs checked before any work --------------------------------
def test_non_utf8_case_file_names_the_file(tmp_path, capsys):
    case = tmp_path / "latin1.toml"
    case.write_bytes(_cylinder_text().replace("Verification", "V\xe9rification").encode("latin-1"))
    assert run(["fea", "run", str(case), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert f"CASE = {str(case)!r} is not allowed: not UTF-8 text" in err
    assert not (tmp_path / "o").exists()


def test_directory_as_case_is_named_as_such(tmp_path, capsys):
    assert run(["fea", "run", str(tmp_path), "--out", str(tmp_path / "o")]) == 2
    assert "is a directory, need a file" in capsys.readouterr().err


@pytest.mark.parametrize("where", ["a file", "under a file"])
def test_unwritable_out_is_refused_before_meshing(tmp_path, capsys, where):
    blocker = tmp_path / "blocker"
    blocker.write_text("x")
    out = blocker if where == "a file" else blocker / "sub"
    case = tmp_path / "case.toml"
    case.write_text(_cylinder_text())
    assert run(["fea", "run", str(case), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"--out = {str(out)!r} is not allowed" in err
    assert not list(tmp_path.glob("**/*.msh"))


# -- item 3: fit-material --png DIR ------------------------------------------------------------
def test_fit_png_into_an_existing_directory_writes_and_reports_the_same_path(tmp_path, capsys):
    code = run(["fea", "fit-material", str(EXAMPLES / "my_test.csv"), "--strain-max", "1.5",
                "--png", str(tmp_path), "--json"])
    result = json.loads(capsys.readouterr().out)
    assert code == 0
    assert result["png"] == str(tmp_path / "fit.png")
    assert Path(result["png"]).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not Path(str(tmp_path) + ".png").exists()  # the old bug wrote DIR.png


def test_fit_png_without_suffix_is_refused(tmp_path, capsys):
    code = run(["fea", "fit-material", str(EXAMPLES / "my_test.csv"), "--strain-max", "1.5",
                "--png", str(tmp_path / "picture")])
    assert code == 2
    assert "--png" in capsys.readouterr().err
    assert not list(tmp_path.iterdir())


def test_fit_non_utf8_csv_names_the_file(tmp_path, capsys):
    bad = tmp_path / "bad.csv"
    bad.write_bytes(b"mode,stretch,nominal_stress_mpa\nuniaxial,1.1,0.01\xff\n")
    assert run(["fea", "fit-material", str(bad), "--strain-max", "1"]) == 2
    assert f"FILE = {str(bad)!r} is not allowed: not UTF-8 text" in capsys.readouterr().err


# -- item 22: pictures skipped in batch, cheap in 2D, no VTK noise -----------------------------
def test_batch_callers_skip_the_picture(tmp_path):
    data = tomllib.loads(CYLINDER.read_text())
    data["mesh"]["size_mm"] = 2.5
    data["load"]["steps"] = 2
    result = run_case(case_from_dict(data), tmp_path, png=False)
    assert result["converged"]
    assert not (tmp_path / "deformed.png").exists()
    assert (tmp_path / "summary.json").is_file()


@pytest.mark.parametrize("example", ["thick_cylinder", "thick_sphere"])
def test_pictures_are_written_with_a_clean_stderr(tmp_path, capfd, example):
    """2D draws with matplotlib, 3D with VTK, whose headless-host warnings ("bad X server
    connection") are muted inside the render."""
    data = tomllib.loads((EXAMPLES / f"{example}.toml").read_text())
    data["load"]["steps"] = 2
    data["mesh"]["size_mm"] = 2.5
    result = run_case(case_from_dict(data), tmp_path)
    assert "png_error" not in result
    head = (tmp_path / "deformed.png").read_bytes()[:24]
    assert head[:8] == b"\x89PNG\r\n\x1a\n"
    assert (int.from_bytes(head[16:20], "big"), int.from_bytes(head[20:24], "big")) == (1000, 800)
    err = capfd.readouterr().err
    assert "X server" not in err and "vtk" not in err.lower()


# -- item 23: the README's fit-material input ships -------------------------------------------
def test_shipped_fit_example_recovers_its_synthetic_law(capsys):
    """fea/examples/my_test.csv is the Yeoh law C10 = 0.012, C20 = 9e-4, C30 = -6e-6 MPa with
    a +-0.5 % ripple; its fit reproduces the law's stress within the ripple."""
    code = run(["fea", "fit-material", str(EXAMPLES / "my_test.csv"), "--strain-max", "1.5",
                "--order", "3", "--json"])
    result = json.loads(capsys.readouterr().out)
    assert code == 0
    lam = np.linspace(1.05, 2.5, 30)
    exact = nominal_stress("uniaxial", lam, 0.012, 0.0009, -6.0e-6)
    fitted = nominal_stress("uniaxial", lam, result["c10_mpa"], result["c20_mpa"],
                            result["c30_mpa"])
    assert np.abs(fitted / exact - 1.0).max() < 0.01


def test_a_staged_deflation_is_physical_and_matches_the_direct_load():
    """Inflate to 6 kPa, then deflate to 3 kPa (two stages): the cavity shrinks while its
    pressure falls, which the admissibility test must accept (the second-order work
    dp dV > 0); the end state is the one 3 kPa gives directly (hyperelastic: path
    independent)."""
    region = ring_region(5.0, 10.0, 2, 4, "plane_strain")
    material = {"*": YeohMaterial(0.011, 0.0002)}
    fixed = [Fixed("x0", (0,)), Fixed("y0", (1,))]
    staged = Problem(region, material, fixed,
                     [Pressure("inner", 0.006, path=((0.0, 0.0), (0.5, 1.0), (1.0, 0.5)))])
    sol = solve(staged, Job(steps=4))
    assert sol.converged, sol.message
    volumes = [st.cavity_volumes_mm3["inner"] for st in sol.steps]
    assert volumes[-1] < max(volumes)  # it did deflate
    direct = solve(Problem(region, material, fixed, [Pressure("inner", 0.003)]), Job(steps=2))
    assert sol.steps[-1].u == pytest.approx(direct.steps[-1].u, abs=1e-8)
