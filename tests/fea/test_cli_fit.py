"""``pasoro fea fit-material``: in-process through the real entry point, and one subprocess."""

from __future__ import annotations

import json
import subprocess
import sys
from importlib import resources
from pathlib import Path

import numpy as np
import pytest

from fea.materials.homogeneous import nominal_stress
from validation.cli import run

DATA = resources.files("fea.materials").joinpath("data")
TRELOAR = str(DATA.joinpath("treloar_1944.csv"))
DS30 = str(DATA.joinpath("dragon_skin_30.csv"))


def _json(capsys: pytest.CaptureFixture, argv: list[str]) -> tuple[int, dict]:
    code = run(argv)
    out = capsys.readouterr().out
    return code, json.loads(out) if code == 0 else {}


def test_fit_synthetic_file_recovers_coefficients(tmp_path: Path, capsys) -> None:
    c = (0.02, 0.0015, -2.0e-5)
    lam = np.linspace(1.05, 3.0, 30)
    f = tmp_path / "syn.csv"
    f.write_text(
        "mode,stretch,nominal_stress_mpa\n"
        + "".join(
            f"uniaxial,{x:.17g},{y:.17g}\n"
            for x, y in zip(lam, nominal_stress("uniaxial", lam, *c), strict=True)
        )
    )
    code, out = _json(
        capsys, ["fea", "fit-material", str(f), "--strain-max", "5", "--order", "3", "--json"]
    )
    assert code == 0
    np.testing.assert_allclose([out["c10_mpa"], out["c20_mpa"], out["c30_mpa"]], c, rtol=1e-9)
    assert out["points"] == 30
    assert out["r2"] == pytest.approx(1.0, abs=1e-12)


def test_fit_treloar_all_modes_with_png(tmp_path: Path, capsys) -> None:
    png = tmp_path / "t.png"
    code, out = _json(
        capsys,
        [
            "fea",
            "fit-material",
            TRELOAR,
            "--strain-max",
            "7",
            "--order",
            "3",
            "--png",
            str(png),
            "--json",
        ],
    )
    assert code == 0
    assert set(out) >= {
        "c10_mpa",
        "c20_mpa",
        "c30_mpa",
        "r2",
        "points",
        "strain_range",
        "rmse_mpa",
        "png",
    }
    assert out["points"] == 53
    assert sorted(out["modes"]) == ["equibiaxial", "pure_shear", "uniaxial"]
    assert 0.17 <= out["c10_mpa"] <= 0.19
    assert png.read_bytes()[:4] == b"\x89PNG"


def test_mode_selection_and_strain_max(capsys) -> None:
    code, out = _json(
        capsys,
        ["fea", "fit-material", TRELOAR, "--strain-max", "1.0", "--mode", "uniaxial", "--json"],
    )
    assert code == 0
    assert out["modes"] == ["uniaxial"]
    # Treloar's uniaxial stretches <= 2.0: 1.02, 1.125, 1.24, 1.39, 1.585, 1.90 -> 6 points.
    assert out["points"] == 6
    assert out["strain_range"] == pytest.approx([0.02, 0.90])
    assert "residuals_mpa" not in out
    code, out = _json(
        capsys,
        [
            "fea",
            "fit-material",
            TRELOAR,
            "--strain-max",
            "1.0",
            "--mode",
            "uniaxial",
            "--residuals",
            "--json",
        ],
    )
    res = out["residuals_mpa"]["uniaxial"]
    assert res["stretch"] == pytest.approx([1.02, 1.125, 1.24, 1.39, 1.585, 1.90])
    assert np.sqrt(np.mean(np.square(res["residual_mpa"]))) == pytest.approx(out["rmse_mpa"])


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--strain-max", "-1"], "--strain-max = -1.0 is not allowed"),
        (["--strain-max", "nan"], "--strain-max = nan is not allowed"),
        (["--strain-max", "0.01"], "--strain-max = 0.01 is not allowed: it keeps 0 points"),
        (["--strain-max", "2", "--mode", "equibiaxial"], "--mode = 'equibiaxial' is not allowed"),
        (["--strain-max", "2", "--stability-range", "2", "1"], "--stability-range = 2.0 1.0"),
    ],
)
def test_bad_flags_exit_2_naming_the_flag(argv: list[str], message: str, capsys) -> None:
    code = run(["fea", "fit-material", DS30, *argv, "--json"])
    err = capsys.readouterr().err
    assert code == 2
    assert message in err
    assert "Traceback" not in err
    assert len(err.strip().splitlines()) == 1


def test_bad_file_and_columns(tmp_path: Path, capsys) -> None:
    assert run(["fea", "fit-material", str(tmp_path / "none.csv"), "--strain-max", "1"]) == 2
    assert "FILE = " in capsys.readouterr().err
    bad = tmp_path / "bad.csv"
    bad.write_text("mode,stretch,stress\nuniaxial,1.1,0.2\n")
    assert run(["fea", "fit-material", str(bad), "--strain-max", "1"]) == 2
    assert "nominal_stress_mpa" in capsys.readouterr().err


def test_subprocess_prints_exactly_one_json_object() -> None:
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "validation.cli",
            "fea",
            "fit-material",
            DS30,
            "--strain-max",
            "2",
            "--json",
        ],
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    assert out["points"] == 87
    assert out["stability"]["stable"] is True
    assert out["c10_mpa"] > 0


def test_library_name_refits_shipped_data(capsys) -> None:
    from fea.materials.library import library_entry

    code, out = _json(
        capsys, ["fea", "fit-material", "Dragon Skin 30", "--strain-max", "2", "--json"]
    )
    assert code == 0
    assert out["file"].endswith("dragon_skin_30.csv")
    assert out["c10_mpa"] == pytest.approx(library_entry("dragon-skin-30")["c10_mpa"], rel=1e-12)
    assert run(["fea", "fit-material", "steel", "--strain-max", "2"]) == 2
    assert "FILE = 'steel' is not allowed: no such file" in capsys.readouterr().err
