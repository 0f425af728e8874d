"""The ``[part]`` table: its errors name the key; the mesh is built once and reused by hash;
the resolved case points ``fea`` at a mesh it reads with the contract's groups."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from fea.mesh_io import read_msh
from geometry import fea_mesh
from validation import parts


def _case(**part):
    return {"part": {"kind": "fau", "analysis": "axisymmetric", **part},
            "material": {"name": "dragon-skin-10-medium"}}


@pytest.mark.parametrize(("part", "match"), [
    ({"kind": "bellows"}, r"^part\.kind = 'bellows' is not allowed"),
    ({"analysis": "2d"}, r"^part\.analysis = '2d' is not allowed"),
    ({"kind": "robot"}, r"^part\.analysis = 'axisymmetric' is not allowed: the robot"),
    ({"size_mm": 0.1}, r"^part\.size_mm = 0\.1 is not allowed"),
    ({"size_mm": "fine"}, r"^part\.size_mm = 'fine' is not allowed"),
    ({"thin_elements": 2.5}, r"^part\.thin_elements = 2\.5 is not allowed"),
    ({"wire": 1}, r"^part\.wire is not allowed: unknown key"),
    ({"config": "missing.toml"}, r"^part\.config = .*missing\.toml.* no such file"),
])
def test_part_errors_name_the_key(tmp_path, part, match):
    with pytest.raises(ValueError, match=match):
        parts.resolve_part(_case(**part), tmp_path, tmp_path / "cache")
    assert not (tmp_path / "cache").exists() or not any((tmp_path / "cache").iterdir())


def test_part_and_geometry_are_exclusive(tmp_path):
    case = {**_case(), "geometry": {"kind": "mesh", "file": "x.msh"}}
    with pytest.raises(ValueError, match=r"^geometry is not allowed together with part"):
        parts.resolve_part(case, tmp_path, tmp_path)


def test_bad_geometry_config_names_the_file_and_key(tmp_path):
    (tmp_path / "g.toml").write_text("[fau]\nheight = 3\n")
    expected = r"^part\.config = 'g\.toml': fau\.height = 3 is not allowed: unknown key"
    with pytest.raises(ValueError, match=expected):
        parts.resolve_part(_case(config="g.toml"), tmp_path, tmp_path / "cache")


def test_case_without_part_is_unchanged(tmp_path):
    case = {"geometry": {"kind": "thick_cylinder"}}
    assert parts.resolve_part(case, tmp_path, tmp_path) == (case, None)


def test_mesh_is_built_once_and_reused_by_hash(tmp_path, monkeypatch):
    cache = tmp_path / "cache"
    case = _case()
    out, mesh = parts.resolve_part(case, tmp_path, cache)
    assert "part" in case and "part" not in out  # the input is not modified
    assert out["material"] == case["material"]
    assert out["geometry"] == {"kind": "mesh", "file": mesh["path"], "analysis": "axisymmetric"}
    assert mesh["cached"] is False
    assert mesh["input_hash"] == fea_mesh.input_hash("fau", "axisymmetric",
                                                     parts.DEFAULT_GEOMETRY)
    side = json.loads(Path(mesh["sidecar"]).read_text())
    assert side["input_hash"] == mesh["input_hash"] and side["mesh_file"] == "fau_axisymmetric_" \
        + mesh["input_hash"][:16] + ".msh"
    stamp = (cache / side["mesh_file"]).stat().st_mtime_ns

    def no_meshing(*args, **kwargs):
        raise AssertionError("re-meshed although the hash matched")

    monkeypatch.setattr(fea_mesh, "build_fea_mesh", no_meshing)
    out2, mesh2 = parts.resolve_part(case, tmp_path, cache)
    assert mesh2["cached"] is True and out2 == out
    assert (cache / side["mesh_file"]).stat().st_mtime_ns == stamp
    # another input is another hash: it must mesh again
    with pytest.raises(AssertionError, match="re-meshed"):
        parts.resolve_part(_case(size_mm=2.0), tmp_path, cache)
    assert sorted(p.name for p in cache.iterdir()) == sorted(
        [side["mesh_file"], side["mesh_file"].replace(".msh", ".json")])


def test_config_is_relative_to_the_case_and_changes_the_hash(tmp_path):
    (tmp_path / "cases").mkdir()
    (tmp_path / "cases" / "tall.toml").write_text("[fau]\nheight_mm = 30.0\n")
    out, mesh = parts.resolve_part(_case(config="tall.toml"), tmp_path / "cases",
                                   tmp_path / "cache")
    assert mesh["geometry"]["fau"]["height_mm"] == 30.0
    assert mesh["input_hash"] != fea_mesh.input_hash("fau", "axisymmetric",
                                                     parts.DEFAULT_GEOMETRY)
    region = read_msh(out["geometry"]["file"], "axisymmetric")
    z = region.mesh.p[1]
    assert z.max() == pytest.approx(30.0)


def test_fea_reads_the_resolved_meshes_with_the_contract_groups(tmp_path):
    for part, analysis in (({"kind": "fae"}, "axisymmetric"),
                           ({"kind": "fau", "analysis": "3d", "size_mm": 6.0,
                             "thin_elements": 1}, "3d")):
        out, mesh = parts.resolve_part(_case(**part), tmp_path, tmp_path / "cache")
        region = read_msh(out["geometry"]["file"], out["geometry"]["analysis"])
        assert region.analysis == analysis
        assert set(region.subdomains) == {"silicone"}
        layers = 3 if part["kind"] == "fae" else 1
        want = {"base", "top"} | {f"cavity_L{j}" for j in range(1, layers + 1)}
        if analysis == "axisymmetric":
            want.add("axis")
        assert set(region.boundaries) == want
        assert mesh["groups"]["coil"] > 0


def test_cli_fea_mesh_writes_mesh_and_sidecar(tmp_path):
    import subprocess
    import sys

    out = tmp_path / "fae.msh"
    cmd = [sys.executable, "-m", "validation.cli", "geometry", "fea-mesh", "--kind", "fae",
           "--analysis", "axisymmetric", "--out", str(out), "--json", "--quiet"]
    res = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr
    data = json.loads(res.stdout)
    assert data["path"] == str(out) and out.is_file()
    assert json.loads(out.with_suffix(".json").read_text())["elements"] == data["elements"]
    bad = subprocess.run([*cmd[:-2], "--size-mm", "0"], capture_output=True, text=True,
                         timeout=300)
    assert bad.returncode == 2
    assert bad.stderr.startswith("pasoro: error: --size-mm = 0.0 is not allowed")
