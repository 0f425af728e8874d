"""``pasoro geometry build``: JSON contract, files, errors (in-process and one subprocess)."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import pytest
import trimesh

from geometry import profile
from geometry.parameters import FAUParameters
from validation.cli import run

EXAMPLE = Path(__file__).resolve().parents[2] / "geometry" / "examples" / "fau.toml"
FAU = FAUParameters()


def test_build_fau_in_process_json(tmp_path, capfd):
    code = run(["geometry", "build", str(EXAMPLE), "--out", str(tmp_path), "--size-mm", "4",
                "--wire-elements", "6", "--json"])
    captured = capfd.readouterr()  # file-descriptor level: VTK writes to fd 2 directly
    assert code == 0
    data = json.loads(captured.out)
    # progress on stderr although it is not a terminal: plain lines, the first at once, then
    # at most one per 5 s (heartbeats while gmsh meshes), and the last when the build is done
    lines = captured.err.splitlines()
    assert lines[0].startswith("[build fau] 0/5 CAD")
    assert lines[-1].startswith("[build fau] 5/5 done")
    assert "bad X server" not in captured.err
    # the pre-meshing estimate (docs/geometry.md: fitted within 15 % on six gmsh meshes)
    assert 0.7 <= data["mesh"]["estimated_elements"] / data["mesh"]["elements"] <= 1.4
    for key in ("files", "silicone_volume_mm3", "cavity_volume_mm3", "bonding_area_mm2", "mesh"):
        assert key in data
    assert {"path", "nodes", "elements", "min_scaled_jacobian"} <= set(data["mesh"])
    assert data["silicone_volume_mm3"] == pytest.approx(profile.silicone_volume_mm3(FAU), rel=1e-4)
    assert data["cavity_volume_mm3"] == pytest.approx(profile.cavity_volume_mm3(FAU))
    assert data["bonding_area_mm2"] == pytest.approx(math.pi * 15.0**2)
    # the straight tetra's scaled Jacobian: no sliver; gmsh's minSJ (1 for any P2) is not it
    assert 0.01 <= data["mesh"]["min_scaled_jacobian"] < 1.0
    assert data["axisymmetric_mesh"]["element_type"] == "triangle6"
    # meshed coil: inscribed facets, between the 6-gon (per wire circle) and the CAD helix
    hexagon = 6 / (2 * math.pi) * math.sin(2 * math.pi / 6)
    meshed, cad = data["meshed_coil_volume_mm3"], data["coil_volume_mm3"]
    assert data["mesh"]["volumes_mm3"]["coil"] == meshed and data["mesh"]["wire_elements"] == 6
    assert 0.98 * hexagon * cad <= meshed < cad
    for f in data["files"]:
        assert Path(f).is_file() and Path(f).stat().st_size > 0
    for part in data["parts"]:
        assert part["watertight"] and trimesh.load(part["path"]).is_watertight
    png = [f for f in data["files"] if f.endswith(".png")]
    assert len(png) == 1 and Path(png[0]).stat().st_size > 10_000


@pytest.mark.parametrize(
    ("argv", "fragment"),
    [
        (["--size-mm", "0"], "--size-mm = 0.0 is not allowed"),
        (["--size-mm", "nan"], "--size-mm = nan is not allowed"),
        (["--thin-elements", "0"], "--thin-elements = 0 is not allowed"),
        (["--wire-elements", "2"], "--wire-elements = 2 is not allowed: integer in [3, 24]"),
    ],
)
def test_bad_flags_exit_2_with_one_line(tmp_path, capsys, argv, fragment):
    code = run(["geometry", "build", "--out", str(tmp_path), *argv])
    err = capsys.readouterr().err
    assert code == 2 and fragment in err and "Traceback" not in err
    assert not any(tmp_path.iterdir())  # nothing built


def test_config_errors_exit_2(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text("[fau]\nexpansion_wall_thickness_mm = 0.6\n")
    assert run(["geometry", "build", str(bad), "--out", str(tmp_path / "o")]) == 2
    assert "expansion_wall_thickness_mm = 0.6" in capsys.readouterr().err
    bad.write_text("[fae]\nchanel_diameter_mm = 1.0\n")
    assert run(["geometry", "build", str(bad), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "fae.chanel_diameter_mm" in err and "channel_diameter_mm" in err
    bad.write_text('[fau]\nheight_mm = 25.0\n[mold]\nmold_material = "wood"\n')
    assert run(["geometry", "build", str(bad), "--out", str(tmp_path / "o")]) == 2
    assert "mold_material = 'wood' is not allowed" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_subprocess_help_and_bad_config(tmp_path):
    # a real process: exit codes and one-line errors as a user sees them (building itself is
    # covered in-process above, to keep the suite fast)
    cmd = [sys.executable, "-m", "validation.cli", "geometry", "build"]
    proc = subprocess.run([*cmd, "--help"], capture_output=True, text=True, timeout=120,
                          check=False)
    assert proc.returncode == 0 and "--size-mm" in proc.stdout and "mm" in proc.stdout
    bad = tmp_path / "bad.toml"
    bad.write_text("[fau]\ncoil_diameter_mm = 29.5\n")
    proc = subprocess.run([*cmd, str(bad), "--out", str(tmp_path / "o"), "--json"],
                          capture_output=True, text=True, timeout=120, check=False)
    assert proc.returncode == 2 and proc.stdout == ""
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "coil_diameter_mm = 29.5" in lines[0]
