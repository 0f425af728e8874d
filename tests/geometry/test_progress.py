"""Long work reports through the callback, also during one long gmsh call (issue 9: 21); the
one gmsh session manager always finalises and nests safely (issue 8); previews print no VTK
warning (issue 9: 22)."""

from __future__ import annotations

import io
import subprocess
import sys
import time

import pytest

from geometry import solids
from geometry.progress import heartbeat
from validation.edge.progress import ProgressRenderer


def test_heartbeat_reports_while_the_body_blocks():
    calls = []
    with heartbeat(lambda *a: calls.append(a), "build fau", 1, 4, "tetra10 mesh",
                   every_s=0.05):
        time.sleep(0.6)  # stands in for gmsh.model.mesh.generate, which does not return
    assert calls[0] == ("build fau", 1, 4, "tetra10 mesh")
    assert len(calls) >= 3  # at least a few beats, however loaded the machine
    assert all(c[:3] == ("build fau", 1, 4) and c[3].startswith("tetra10 mesh (") for c in
               calls[1:])
    n = len(calls)
    time.sleep(0.2)
    assert len(calls) == n  # the beat stops with the body


def test_heartbeat_stops_on_an_exception():
    calls = []
    with pytest.raises(RuntimeError), heartbeat(lambda *a: calls.append(a), "s", 0, 1, "x",
                                                every_s=0.05):
        raise RuntimeError("meshing failed")
    n = len(calls)
    time.sleep(0.2)
    assert len(calls) == n


def test_plain_lines_when_stderr_is_not_a_terminal():
    """The renderer's non-terminal mode prints the heartbeat as a line every interval."""
    stream = io.StringIO()
    with ProgressRenderer(stream=stream, interval_s=0.1, live=False) as progress, \
            heartbeat(progress, "build fae", 1, 5, "tetra10 mesh", every_s=0.02):
        time.sleep(0.7)
    lines = stream.getvalue().splitlines()
    assert len(lines) >= 3 and all(line.startswith("[build fae] 1/5 tetra10 mesh") for line in
                                   lines)


def test_gmsh_session_finalises_on_an_exception():
    import gmsh

    with pytest.raises(ValueError), solids.gmsh_session():
        assert gmsh.isInitialized()
        raise ValueError("a build failed")
    assert not gmsh.isInitialized()


def test_nested_gmsh_session_keeps_the_outer_model():
    import gmsh

    with solids.gmsh_session(name="outer"):
        gmsh.model.occ.addBox(0, 0, 0, 1, 2, 3)
        gmsh.model.occ.synchronize()
        with pytest.raises(RuntimeError), solids.gmsh_session(name="inner"):
            assert gmsh.model.getCurrent() == "inner"
            assert gmsh.model.getEntities(3) == []
            raise RuntimeError("inner failure")
        assert gmsh.isInitialized() and gmsh.model.getCurrent() == "outer"
        assert gmsh.model.occ.getMass(3, 1) == pytest.approx(6.0)
        assert "inner" not in gmsh.model.list()
    assert not gmsh.isInitialized()


def test_preview_prints_no_vtk_warning(tmp_path):
    """A real process without a display: the off-screen PNG is written, stderr stays empty."""
    code = (
        "import sys, pyvista as pv\n"
        "from geometry.preview import offscreen_plotter\n"
        "p = offscreen_plotter((64, 64))\n"
        "p.add_mesh(pv.Sphere())\n"
        "p.screenshot(sys.argv[1])\n"
        "p.close()\n"
    )
    env = {k: v for k, v in __import__("os").environ.items() if k != "DISPLAY"}
    png = tmp_path / "x.png"
    proc = subprocess.run([sys.executable, "-c", code, str(png)], capture_output=True,
                          text=True, timeout=120, check=False, env=env)
    assert proc.returncode == 0, proc.stderr
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "bad X server" not in proc.stderr and "WARN" not in proc.stderr


def test_bench_runs_under_pasoro_and_reports_progress(monkeypatch, capsys):
    """``pasoro geometry bench`` hands the renderer's callback to the benchmark (the run itself
    is minutes long: a benchmark, not a test; docs/geometry.md has a measured run)."""
    import json

    import validation.cli.geometry as edge
    from validation.cli import run

    def fake_run_all(peer, progress):
        progress("bench mesh", 0, 3, "HXT: CAD")
        progress("bench mesh", 3, 3, "HXT: done")
        return {"mesh": {"peer": peer}, "total_s": 0.0}

    monkeypatch.setattr(edge.benchmark, "run_all", fake_run_all)
    assert run(["geometry", "bench", "--no-peer", "--json"]) == 0
    captured = capsys.readouterr()
    assert json.loads(captured.out) == {"mesh": {"peer": False}, "total_s": 0.0}
    assert captured.err.splitlines()[0].startswith("[bench mesh] 0/3 HXT: CAD")
    assert captured.err.splitlines()[-1].startswith("[bench mesh] 3/3 HXT: done")
