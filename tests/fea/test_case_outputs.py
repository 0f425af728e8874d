"""Issue 10 item 4: what a case run reports and keeps.

Independent references: the homogeneous uniaxial stretch of an incompressible Yeoh block
pulled by a follower traction (Cauchy sigma = |p|, nominal P = sigma / lambda), the thick
cylinder's and the thick sphere's closed forms (inflation pressure against inner stretch,
the sphere's pressure maximum), and the volume constraint itself (area ratio = stretch^2).
"""

from __future__ import annotations

import json
import math
import tomllib
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import brentq, minimize_scalar

import fea
from fea.closed_form import YeohCoefficients, inner_stretch
from fea.materials.homogeneous import nominal_stress
from fea.run import run_region
from tests.fea.test_pressure import _sphere_pressure
from validation.cli.fea import case_from_dict
from validation.fea_run import build_region, run_case

EXAMPLES = Path(fea.__file__).parent / "examples"
C10, C20 = 0.011, 0.0002


def _example(name: str, **changes) -> dict:
    data = tomllib.loads((EXAMPLES / f"{name}.toml").read_text())
    for table, values in changes.items():
        data.setdefault(table, {}).update(values)
    return data


def test_elongation_is_the_area_weighted_mean_axial_displacement_of_top():
    """Block 1 x 1 x 2 mm, symmetry supports on x0, y0, z0, its top face pulled by a follower
    pressure of -10 kPa: homogeneous uniaxial stretch with lambda P(lambda) = 10 kPa, so
    elongation = (lambda - 1) * 2 mm."""
    region = build_region("block", lengths_mm=(1.0, 1.0, 2.0), size_mm=0.5)
    region.boundaries["top"] = region.boundaries.pop("z1")
    case = case_from_dict({
        "geometry": {"kind": "mesh", "file": "block.msh", "analysis": "3d"},
        "material": {"model": "yeoh", "c10_mpa": C10, "c20_mpa": C20, "incompressible": True},
        "load": {"cavity": [{"boundary": "top", "pressure_kpa": -10.0}], "steps": 3},
        "constraint": [{"boundary": "x0", "components": ["x"]},
                       {"boundary": "y0", "components": ["y"]},
                       {"boundary": "z0", "components": ["z"]}],
    })
    result = run_region(case, region, None)
    assert result["converged"], result["message"]
    lam = brentq(lambda s: s * nominal_stress("uniaxial", s, C10, C20, 0.0) - 0.010, 1.0, 3.0)
    last = result["steps"][-1]
    assert last["elongation_source"] == "top_mean"
    assert last["elongation_mm"] == pytest.approx((lam - 1.0) * 2.0, rel=1e-6)
    assert last["pressure_kpa"] == {"top": pytest.approx(-10.0)}  # a table, also for one
    growing = [row["elongation_mm"] for row in result["steps"]]
    assert growing == sorted(growing) and growing[0] > 0.0


def test_a_stopped_run_keeps_its_converged_steps(tmp_path):
    """A callback that interrupts after step 2 (as Ctrl-C would): summary.json ("stopped"),
    the two VTU files and the PVD series on disk describe exactly the two converged steps."""
    case = case_from_dict(_example("thick_cylinder", mesh={"size_mm": 2.0},
                                   load={"steps": 5}))
    seen = []

    def stop_after_two(step) -> None:
        seen.append(step)
        if len(seen) == 2:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_case(case, tmp_path, on_step=stop_after_two)
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["status"] == "stopped" and summary["converged"] is False
    assert summary["message"] == "interrupted after 2 converged steps"
    rows = summary["steps"]
    assert [r["load_factor"] for r in rows] == pytest.approx([s.load_factor for s in seen])
    assert sorted(p.name for p in tmp_path.glob("step_*.vtu")) == ["step_001.vtu",
                                                                    "step_002.vtu"]
    entries = ET.parse(tmp_path / "results.pvd").getroot().findall("./Collection/DataSet")
    assert [float(e.get("timestep")) for e in entries] == pytest.approx(
        [r["load_factor"] for r in rows])
    assert all(Path(f).is_file() for f in summary["files"])
    # the kept step is a real one: its cavity area gives the stretch the closed form predicts
    la = rows[-1]["inner_stretch"]
    exact = inner_stretch("cylinder", rows[-1]["pressure_kpa"]["inner"] / 1000.0,
                          YeohCoefficients(C10, C20, 0.0), 5.0, 10.0)
    assert la == pytest.approx(exact, rel=1e-3)


def test_volume_control_from_the_case_file_matches_the_closed_form(tmp_path):
    """[load.volume_control] target_volume_ratio = 2.25 on the quarter ring: the final area
    ratio is 2.25, i.e. inner stretch 1.5, reached at the closed form's 9.530 kPa."""
    data = _example("thick_cylinder", mesh={"size_mm": 1.0}, load={"steps": 4})
    del data["load"]["cavity_pressure_kpa"]
    data["load"]["volume_control"] = {"target_volume_ratio": 2.25}
    result = run_case(case_from_dict(data), None)
    assert result["converged"], result["message"]
    last = result["steps"][-1]
    # the ratio is to the meshed cavity's area, the stretch to the exact A: 1e-4 apart
    assert last["inner_stretch"] == pytest.approx(1.5, rel=1e-3)
    p_kpa = last["pressure_kpa"]["inner"]
    exact = inner_stretch("cylinder", p_kpa / 1000.0, YeohCoefficients(C10, C20, 0.0), 5.0, 10.0)
    assert exact == pytest.approx(1.5, rel=2e-3)
    assert result["pressure_max_kpa"] == {"inner": pytest.approx(p_kpa)}  # monotone here


def test_volume_control_passes_the_sphere_pressure_maximum_and_reports_it():
    """The thick sphere (A = 5, B = 10 mm, the example Yeoh silicone) has a pressure maximum
    near inner stretch 2; volume control to stretch 2.3 passes it, and the reported maximum
    is the closed form's."""
    data = _example("thick_sphere", mesh={"size_mm": 2.5}, load={"steps": 6})
    del data["load"]["cavity_pressure_kpa"]
    data["load"]["volume_control"] = {"target_volume_ratio": 2.3**3}
    result = run_case(case_from_dict(data), None)
    assert result["converged"], result["message"]
    pressures = [row["pressure_kpa"]["inner"] for row in result["steps"]]
    peak = -minimize_scalar(lambda la: -_sphere_pressure(la, 5.0, 10.0, C10, C20),
                            bounds=(1.2, 3.0), method="bounded").fun * 1000.0
    assert result["pressure_max_kpa"]["inner"] == pytest.approx(max(pressures))
    assert max(pressures) > pressures[-1]  # the load path went over the top
    assert max(pressures) == pytest.approx(peak, rel=0.03)  # coarse octant (2.5 mm tets)
    assert math.isclose(result["steps"][-1]["inner_stretch"], 2.3, rel_tol=1e-3)
    assert np.isfinite(pressures).all()


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (lambda d: d["load"].update(volume_control={"target_volume_ratio": 2.0}),
         "load.cavity_pressure_kpa = 9.53 is not allowed: not together with"),
        (lambda d: d["load"].update(volume_control={}),
         "load.volume_control.target_volume_ratio is missing: give exactly one"),
        (lambda d: d["load"].update(volume_control={"target_volume_ratio": -1.0}),
         "load.volume_control.target_volume_ratio = -1.0 is not allowed: must be > 0"),
        (lambda d: d["load"].update(volume_control={"boundary": "outer",
                                                    "target_volume_ratio": 2.0}),
         "load.volume_control.boundary = 'outer' is not allowed"),
    ],
)
def test_volume_control_keys_are_checked(edit, message):
    data = _example("thick_cylinder")
    edit(data)
    with pytest.raises(ValueError) as info:
        case_from_dict(data)
    assert message in str(info.value)


@pytest.mark.parametrize("signame", ["SIGKILL", "SIGTERM"])
def test_a_killed_run_keeps_a_readable_summary_and_its_vtu_files(tmp_path, signame):
    """kill -9 a real ``pasoro fea run`` once two steps are on disk: summary.json is whole
    JSON (written atomically) and every file it lists exists. SIGTERM stops it as Ctrl-C
    does: exit 130, and the summary says "stopped" after its converged steps."""
    import os
    import signal
    import subprocess
    import sys
    import time

    case = tmp_path / "sphere.toml"
    case.write_text((EXAMPLES / "thick_sphere.toml").read_text().replace("steps = 10",
                                                                          "steps = 40"))
    out = tmp_path / "out"
    proc = subprocess.Popen(
        [sys.executable, "-m", "validation.cli", "fea", "run", str(case), "--out", str(out),
         "--no-progress"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
        env={**os.environ, "MPLBACKEND": "Agg"})
    try:
        deadline = time.monotonic() + 400
        while time.monotonic() < deadline and proc.poll() is None:
            summary_path = out / "summary.json"
            if summary_path.is_file() and len(json.loads(summary_path.read_text())["steps"]) >= 2:
                break
            time.sleep(0.2)
        assert proc.poll() is None, "the run ended before it could be killed"
        proc.send_signal(getattr(signal, signame))
        code = proc.wait(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    summary = json.loads((out / "summary.json").read_text())
    assert len(summary["steps"]) >= 2
    if signame == "SIGKILL":
        assert summary["status"] == "running"
    else:
        assert code == 130 and summary["status"] == "stopped" and not summary["converged"]
        assert summary["message"] == f"interrupted after {len(summary['steps'])} converged steps"
    assert all(Path(f).is_file() for f in summary["files"])
    vtu = sorted(out.glob("step_*.vtu"))
    assert len(vtu) >= len(summary["steps"])  # a step's VTU is written before its row
