"""Bad mold settings and CLI input: clear errors naming the field, before any boolean work."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from geometry.mold.settings import MoldSettings
from geometry.spec import GeometrySpec
from validation.edge.errors import validate


@pytest.mark.parametrize(
    ("field", "value", "allowed"),
    [
        ("clearance_mm", 0.0, "(0, 1] mm"),
        ("clearance_mm", -0.2, "(0, 1] mm"),
        ("clearance_mm", 1.5, "(0, 1] mm"),
        ("min_wall_mm", 1.0, "[1.2, 20] mm"),
        ("mold_margin_mm", 2.0, "[2.4, 50] mm"),
        ("sprue_diameter_mm", 0.0, "[2, 20] mm"),
        ("vent_diameter_mm", float("nan"), "[0.8, 10] mm"),
        ("coil_seat_width_mm", 2.0, "[2.6, 10] mm"),
        ("mold_material", "wood", "ABS, ASA, PETG, PLA, silicone"),
        ("core_material", "ice", "casting_wax, paraffin"),
        ("segments", 8, "24..512"),
    ],
)
def test_bad_setting_names_field_value_and_range(field, value, allowed):
    with pytest.raises(ValueError) as err:
        MoldSettings(**{field: value}).validate()
    message = str(err.value)
    assert message.startswith(f"{field} = ")
    assert allowed in message


def test_keys_must_fit_in_the_margin():
    with pytest.raises(ValueError, match=r"key_diameter_mm = 6\.0 is not allowed"):
        MoldSettings(key_diameter_mm=6.0).validate()
    with pytest.raises(ValueError, match=r"core_print_length_mm = 7\.5 is not allowed"):
        MoldSettings(core_print_length_mm=7.5).validate()


def test_unknown_mold_key_is_an_error():
    with pytest.raises(ValueError, match=r"mold\.clearence_mm = 0\.2 is not allowed: unknown key"):
        validate(GeometrySpec, {"mold": {"clearence_mm": 0.2}})


def test_cli_rejects_bad_flags_before_building(monkeypatch, capsys, tmp_path):
    import geometry.mold
    from validation.cli import run

    def boom(*args, **kwargs):
        raise AssertionError("solid work started before validation")

    for name in ("build_mold_set", "fau_cast", "fae_cast"):
        monkeypatch.setattr(geometry.mold, name, boom)
    out = str(tmp_path / "o")
    cases = [
        (["--clearance-mm", "-0.1"], "--clearance-mm = -0.1 is not allowed: (0, 1] mm"),
        (["--what", "gripper"], "--what = 'gripper' is not allowed"),
        (["--mold-material", "wood"], "--mold-material = 'wood' is not allowed"),
        (["--mold-margin-mm", "2"], "--mold-margin-mm = 2.0 is not allowed: [2.4, 50] mm"),
    ]
    for extra, expected in cases:
        code = run(["geometry", "mold", "--out", out, *extra])
        err = capsys.readouterr().err
        assert code == 2
        assert expected in err
        assert err.count("\n") == 1 and "Traceback" not in err
        assert not Path(out).exists()  # refused before the output directory was made
    bad = tmp_path / "bad.toml"
    bad.write_text("[mold]\nclearance_mm = 0.2\nwall = 3\n", encoding="utf-8")
    assert run(["geometry", "mold", str(bad), "--out", out]) == 2
    assert "mold.wall = 3 is not allowed: unknown key" in capsys.readouterr().err
    # a value from the file keeps its field name; a flag overriding it is what is checked
    bad.write_text("[mold]\nclearance_mm = 5.0\n", encoding="utf-8")
    assert run(["geometry", "mold", str(bad), "--out", out]) == 2
    assert "error: mold.clearance_mm = 5.0 is not allowed" in capsys.readouterr().err
    assert run(["geometry", "mold", str(bad), "--out", out, "--clearance-mm", "2"]) == 2
    assert "--clearance-mm = 2.0 is not allowed" in capsys.readouterr().err
    bad.write_text("[fau]\nouter_diameter_mm = -30\n", encoding="utf-8")
    assert run(["geometry", "mold", str(bad), "--out", out]) == 2
    assert "outer_diameter_mm = -30" in capsys.readouterr().err


def test_cli_fau_mold_set_in_process(capsys, tmp_path):
    from validation.cli import run

    config = tmp_path / "petg.toml"
    config.write_text('[mold]\ncore_mold_material = "PETG"\n', encoding="utf-8")
    code = run(["geometry", "mold", str(config), "--out", str(tmp_path), "--json"])
    captured = capsys.readouterr()
    result = json.loads(captured.out)
    assert code == 0
    # progress on stderr (not a terminal here: plain lines): build, export of every part, PNG
    err = captured.err
    n = len(result["parts"])
    assert "[mold build] 1/1 fau" in err and f"[mold export] {n}/{n} done" in err
    assert "[mold png] 1/1" in err and "bad X server" not in err
    names = {p["name"] for p in result["parts"]}
    assert {"fau_mold_half_a", "fau_mold_half_b", "fau_mold_base", "fau_core_L1"} <= names
    assert {"fau_core_L1_mold_a", "fau_core_L1_mold_b"} <= names
    for part in result["parts"]:
        assert part["watertight"]
        path = Path(part["path"])
        data = path.read_bytes()
        # binary STL: 80-byte header, uint32 count, 50 bytes per triangle
        count = int.from_bytes(data[80:84], "little")
        assert len(data) == 84 + 50 * count and count == part["triangles"]
    png = Path(result["files"][-1])
    assert png.suffix == ".png" and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert abs(result["cast_volume_mm3"] / result["silicone_volume_mm3"] - 1) < 0.01
    # PETG core mold: no wax/PLA warning
    assert not any("softens" in w for w in result["warnings"])


def test_cli_subprocess_default_pla_warns(tmp_path):
    """A real process: the default (PLA core mold) warns about the 85 C wax."""
    proc = subprocess.run(
        [sys.executable, "-m", "validation.cli", "geometry", "mold", "--out", str(tmp_path),
         "--json", "--no-png"],
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr
    result = json.loads(proc.stdout)
    assert any("PLA" in w and "85 C" in w for w in result["warnings"])
    assert set(result) >= {"files", "parts", "cast_volume_mm3", "silicone_volume_mm3", "warnings"}
