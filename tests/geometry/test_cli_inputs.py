"""Bad input to ``pasoro geometry build/mold`` is refused before any work (issue 9: 18-20, 23),
flags override file keys, and the shape of issue 8 holds for ``geometry`` (no CLI libraries).
None of these tests meshes: each refusal is checked to come before CAD work and files."""

from __future__ import annotations

import ast
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from geometry import mesh_budget, spec
from geometry.parameters import FAUParameters, RobotGeometryParameters
from validation.cli import run
from validation.edge.errors import validate
from validation.edge.files import read_toml

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "geometry" / "examples"


@pytest.fixture
def no_build(monkeypatch):
    """Fail the test if any CAD/mold work starts; record what the build would have got."""
    import validation.cli.geometry as edge

    calls = []

    def record(params, what, out, settings, **kwargs):
        calls.append((params, what, settings, kwargs))
        return {"what": what, "files": [], "mesh": {}}

    def boom(*args, **kwargs):
        raise AssertionError("work started before validation")

    monkeypatch.setattr(edge, "build_outputs", record)
    monkeypatch.setattr(edge, "build_for", boom)
    return calls


def _refused(capsys, argv):
    code = run(argv)
    err = capsys.readouterr().err
    assert code == 2 and "Traceback" not in err and err.count("\n") == 1, err
    return err


# -- 18: messages name the right key, with a sane range --------------------------------------


def test_huge_outer_diameter_blames_outer_diameter(tmp_path, capsys, no_build):
    cfg = tmp_path / "big.toml"
    cfg.write_text("[fau]\nouter_diameter_mm = 1e9\n")
    err = _refused(capsys, ["geometry", "build", str(cfg), "--out", str(tmp_path / "o")])
    assert "fau.outer_diameter_mm = 1000000000.0 is not allowed: must be in (0, 500] mm" in err
    assert "coil_diameter_mm" not in err


def test_thick_wire_blames_the_wire(tmp_path, capsys, no_build):
    cfg = tmp_path / "wire.toml"
    cfg.write_text("[fau]\nwire_diameter_mm = 7\n")
    err = _refused(capsys, ["geometry", "mold", str(cfg), "--out", str(tmp_path / "o")])
    # side wall 6 mm, 1 mm castable silicone each side: the wire may be at most 4 mm
    assert "fau.wire_diameter_mm = 7.0 is not allowed" in err
    assert "allowed wire_diameter_mm in (0, 4]" in err


def test_wire_limit_is_the_side_wall_minus_two_castable_walls():
    fau = FAUParameters()
    limit = fau.side_wall_thickness_mm - 2 * fau.min_wall_mm
    # at the limit the wire fits; the coil diameter check then decides (its band is a point)
    with pytest.raises(ValueError, match="coil_diameter_mm"):
        FAUParameters(wire_diameter_mm=limit)
    with pytest.raises(ValueError, match=r"wire_diameter_mm = 4\.01"):
        FAUParameters(wire_diameter_mm=limit + 0.01)


def test_non_utf8_config_names_the_file(tmp_path, capsys, no_build):
    cfg = tmp_path / "latin1.toml"
    cfg.write_bytes("[fau]\n# Durchmesser \u00e4\nheight_mm = 25.0\n".encode("latin-1"))
    for command in ("build", "mold"):
        err = _refused(capsys, ["geometry", command, str(cfg), "--out", str(tmp_path / "o")])
        assert f"CONFIG = '{cfg}' is not allowed: not UTF-8 text" in err


def test_directory_as_config_says_directory(tmp_path, capsys, no_build):
    for command in ("build", "mold"):
        err = _refused(capsys, ["geometry", command, str(tmp_path), "--out", str(tmp_path / "o")])
        assert "CONFIG" in err and "is a directory" in err and "no such file" not in err


# -- 19: unwritable output refused before work, naming the flag ------------------------------


@pytest.mark.parametrize("command", ["build", "mold"])
def test_out_under_a_regular_file_is_refused(tmp_path, capsys, no_build, command):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    err = _refused(capsys, ["geometry", command, "--out", str(blocker / "sub")])
    assert err.startswith("pasoro: error: --out = ") and "is not a directory" in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file"]  # no stray files


@pytest.mark.parametrize("command", ["build", "mold"])
def test_out_in_a_read_only_directory_is_refused(tmp_path, capsys, no_build, command):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o500)
    try:
        if os.access(ro, os.W_OK):
            pytest.skip("running as a user who may write anywhere (root)")
        err = _refused(capsys, ["geometry", command, "--out", str(ro / "out")])
        assert "--out = " in err and "not writable" in err
        assert not any(ro.iterdir())
    finally:
        ro.chmod(0o700)


# -- 20: the element count is estimated and bounded before meshing --------------------------


def test_tiny_size_in_the_file_is_refused_quickly(tmp_path, capsys, no_build):
    cfg = tmp_path / "tiny.toml"
    cfg.write_text("[mesh]\nsize_mm = 0.0001\n")
    start = time.perf_counter()
    err = _refused(capsys, ["geometry", "build", str(cfg), "--out", str(tmp_path / "o")])
    seconds = time.perf_counter() - start
    assert "mesh.size_mm = 0.0001 is not allowed: about" in err
    assert "limit max_elements = 10000000" in err and "allowed size_mm >=" in err
    assert not (tmp_path / "o").exists() and not no_build
    assert seconds < 30  # measured ~0.1 s; generous for a loaded machine (docs/geometry.md)


def test_tiny_size_flag_is_named_as_the_flag(tmp_path, capsys, no_build):
    err = _refused(capsys, ["geometry", "build", "--out", str(tmp_path / "o"),
                            "--size-mm", "0.0001", "--what", "robot"])
    assert err.startswith("pasoro: error: --size-mm = 0.0001 is not allowed: about")


def test_the_smallest_allowed_size_fits_the_limit():
    """The size the refusal proposes is accepted, and a size just below it is refused."""
    params = RobotGeometryParameters()
    with pytest.raises(ValueError, match="size_mm") as info:
        mesh_budget.check_element_budget(params, "fae", 0.01, 2, 12, 2_000_000)
    proposed = float(str(info.value).rsplit(">=", 1)[1])
    est = mesh_budget.check_element_budget(params, "fae", proposed * 1.01, 2, 12, 2_000_000)
    assert est.total <= 2_000_000
    with pytest.raises(ValueError):
        mesh_budget.check_element_budget(params, "fae", proposed * 0.95, 2, 12, 2_000_000)


def test_estimate_scales_as_the_inverse_cube_of_the_size_in_the_bulk():
    """Independent check of the integration: where the size field is uniform (no thin walls,
    no wire), halving the size multiplies the bulk count by 8. With wire and thin-wall sizes
    finer than both sizes, the bulk term is the silicone away from them."""
    params = RobotGeometryParameters()
    # thin walls and wire sized at the global size: the field is h everywhere
    fau = params.fae.fau
    thin = 1  # t / 1 = 1.2 mm >= both sizes below
    wire = 3  # pi * 1.0 / 3 = 1.05 mm >= both sizes below
    a = mesh_budget.estimate_elements(params, "fau", 1.0, thin, wire)
    b = mesh_budget.estimate_elements(params, "fau", 0.5, thin, wire)
    assert b.bulk / a.bulk == pytest.approx(8.0, rel=0.02)
    # and the bulk volume is the Pappus silicone volume: count * kappa * h^3
    from geometry import profile

    silicone = profile.silicone_volume_mm3(fau, 1)
    assert b.bulk * mesh_budget.KAPPA * 0.5**3 == pytest.approx(silicone, rel=0.02)


def test_flags_override_file_keys(tmp_path, capsys, no_build):
    cfg = tmp_path / "tiny.toml"
    cfg.write_text("[mesh]\nsize_mm = 0.0001\nwire_elements = 8\n")
    code = run(["geometry", "build", str(cfg), "--out", str(tmp_path / "o"), "--size-mm", "3",
                "--no-png"])
    assert code == 0, capsys.readouterr().err
    (_, what, settings, kwargs), = no_build
    assert (what, settings.size_mm, settings.wire_elements) == ("fau", 3.0, 8)
    assert kwargs["preview"] is False


def test_bad_what_names_the_flag(tmp_path, capsys, no_build):
    err = _refused(capsys, ["geometry", "build", "--out", str(tmp_path / "o"), "--what", "arm"])
    assert "--what = 'arm' is not allowed" in err


# -- 23: the README's example inputs ship -----------------------------------------------------


def test_examples_ship_and_validate():
    default = spec.spec_from_dict(read_toml("CONFIG", EXAMPLES / "fau.toml"), "all")
    assert default.parameters() == RobotGeometryParameters()
    mine = spec.spec_from_dict(read_toml("CONFIG", EXAMPLES / "my.toml"), "robot")
    p = mine.parameters()
    # the model's rest length follows the file's FAU height (3 x 24 mm)
    assert p.robot.fae_rest_length_mm == pytest.approx(3 * 24.0)
    assert p.fae.channel_angles_deg == (90.0, 270.0)
    assert mine.mold_settings().core_mold_material == "PETG"
    assert mine.mesh_settings().size_mm == 3.0


def test_unknown_key_error_lists_the_allowed_keys():
    with pytest.raises(ValueError) as info:
        validate(spec.GeometrySpec, {"mesh": {"size": 2.0}})
    assert str(info.value).startswith("mesh.size = 2.0 is not allowed: unknown key; allowed in "
                                      "[mesh]: size_mm, thin_elements, wire_elements")


# -- issue 8: geometry's own modules never import the command line's libraries ---------------


def test_geometry_imports_no_cli_library():
    offenders = []
    for path in sorted((ROOT / "geometry").rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            names = []
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and not node.level:
                names = [node.module or ""]
            for name in names:
                if name.split(".")[0] in ("rich", "argparse", "tomllib", "validation"):
                    offenders.append(f"{path.relative_to(ROOT)}: {name}")
    assert not offenders


def test_core_messages_name_no_flag():
    """Core errors name their own field; only the spec/edge turn it into ``--size-mm``."""
    from geometry.mesh import MeshSettings

    with pytest.raises(ValueError) as info:
        MeshSettings(size_mm=0.0)
    assert str(info.value).startswith("size_mm = 0.0 is not allowed") and "--" not in str(
        info.value)


def test_subprocess_refusal_is_fast_and_one_line(tmp_path):
    cfg = tmp_path / "tiny.toml"
    cfg.write_text("[mesh]\nsize_mm = 0.0001\n")
    proc = subprocess.run(
        [sys.executable, "-m", "validation.cli", "geometry", "build", str(cfg), "--out",
         str(tmp_path / "o"), "--json"],
        capture_output=True, text=True, timeout=120, check=False,
    )
    assert proc.returncode == 2 and proc.stdout == ""
    assert proc.stderr.count("\n") == 1 and "mesh.size_mm = 0.0001" in proc.stderr
    assert not (tmp_path / "o").exists()
