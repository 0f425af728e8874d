"""The report page: self-contained (no external URL), every number of report.json's
comparisons in the page, and in headless Chromium a non-blank screenshot, every image
loaded and a silent console (issue 12, part 4).

The report is built once from the core API with injected inputs (a synthetic FAE result and
a tiny run database), so this module stays well under a minute.
"""

from __future__ import annotations

import json
import re
import shutil
import subprocess
import tempfile
from pathlib import Path

import numpy as np
import pytest

from validation.report import ReportOptions, build_report
from validation.report.fea_source import FeaResult
from validation.report.paper import law_elongation_mm

CHROMIUM = shutil.which("chromium") or ("/usr/bin/chromium"
                                         if Path("/usr/bin/chromium").exists() else None)
FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync"]


def _run_db(path: Path) -> None:
    from hardware.recorder import EventRow, RunDatabase

    db = RunDatabase(path)
    rid = db.create_run("single-sweep", {"groups": [1], "max_kpa": 40.0})
    db.insert_events(rid, [
        EventRow(0.0, "point_done", {"point": k, "targets_kpa": [p, 0, 0], "label": "p",
                                     "p1_kpa": p, "alpha_deg": 1.45 * p, "theta_deg": -60.0})
        for k, p in enumerate([0.0, 10.0, 20.0, 30.0, 40.0])])
    db.finish_run(rid, "success")
    db.close()


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    out = tmp_path_factory.mktemp("report")
    p = np.arange(5.0, 46.0, 5.0)
    fake = FeaResult("fae_axisym", "cached", summary={"analysis": "axisymmetric", "steps": [
        {"pressure_kpa": float(x),
         "elongation_mm": 1.2 * float(law_elongation_mm(x) - law_elongation_mm(0.0))}
        for x in p]}, case_path="synthetic", origin="test")
    _run_db(out / "runs.db")
    opts = ReportOptions(out_dir=out / "r", rig_db=out / "runs.db", quick=True,
                         renders=False, simulate_rig=False, fea_results={"fae_axisym": fake})
    stages = []
    result = build_report(opts, lambda stage, done, total=None, info="": stages.append(stage))
    assert {"quantities", "figures", "page"} <= set(stages)  # progress through the callback
    return result


def test_page_has_no_external_urls(report):
    text = report.html.read_text()
    assert not re.search(r"https?://", text, re.I)
    assert not re.search(r"""(?:src|href|action)\s*=\s*["']?\s*//""", text, re.I)
    assert not re.search(r"url\(\s*['\"]?(?!data:)", text, re.I)  # CSS resources
    assert "<script" not in text.lower()
    for src in re.findall(r"""\bsrc\s*=\s*["']([^"']*)""", text, re.I):
        assert src.startswith("data:image/png;base64,"), src[:60]
    assert len(re.findall(r"<img\b", text)) >= 6  # one figure per quantity


def test_json_holds_the_numbers_of_the_page(report):
    data = json.loads(report.json.read_text())
    text = report.html.read_text()
    comps = [c for q in data["quantities"] for c in q["comparisons"] if c["rmse"] is not None]
    assert len(comps) >= 10
    for c in comps:
        assert f"{c['rmse']:.4g}" in text and f"{c['max_abs']:.4g}" in text
    # the injected FEA is 1.2 x the printed law less its constant: the fit recovers it
    law = data["fea_law"]
    assert law["c1"] == pytest.approx(1.2 * 2.1458, rel=1e-6)
    assert law["c2"] == pytest.approx(1.2 * -0.0161, rel=1e-6)
    assert law["c0"] == pytest.approx(0.0, abs=1e-9)
    sources = {c["source"] for q in data["quantities"] for c in q["curves"]}
    assert {"model_paper", "model_fea", "fea", "experiment", "rig"} <= sources
    assert "simulated_rig" not in sources  # a database was given: no simulator


def _chromium(args: list[str], timeout: float = 90.0) -> subprocess.CompletedProcess:
    with tempfile.TemporaryDirectory() as profile:
        return subprocess.run([CHROMIUM, *FLAGS, f"--user-data-dir={profile}", *args],
                              capture_output=True, text=True, timeout=timeout)


@pytest.mark.skipif(CHROMIUM is None, reason="Debian's chromium is not installed")
def test_chromium_shows_the_page(report, tmp_path):
    from PIL import Image

    shot = tmp_path / "shot.png"
    r = _chromium([f"--screenshot={shot}", "--window-size=1200,3000",
                   report.html.resolve().as_uri()])
    assert shot.is_file(), r.stderr[-2000:]
    pixels = np.asarray(Image.open(shot).convert("L"), dtype=float)
    assert pixels.std() > 10.0  # a blank page is one colour
    # rows of the figures (not only text): many distinct grey levels
    assert np.unique(pixels.astype(int)).size > 50

    # every image decoded, and the console silent: a copy of the page with a check script
    # (the page itself has no script) and console messages logged to stderr
    probe = tmp_path / "probe.html"
    script = ("<script>window.addEventListener('load',()=>{const i=[...document.images];"
              "document.body.setAttribute('data-images',i.length+':'+i.filter(x=>x.complete"
              "&&x.naturalWidth>0).length)});</script>")
    probe.write_text(report.html.read_text().replace("</body>", script + "</body>"))
    r = _chromium(["--enable-logging=stderr", "--v=0", "--virtual-time-budget=5000",
                   "--dump-dom", probe.as_uri()])
    found = re.search(r'data-images="(\d+):(\d+)"', r.stdout)
    assert found, r.stdout[-500:]
    total, loaded = map(int, found.groups())
    assert total >= 6 and loaded == total
    console = [line for line in r.stderr.splitlines() if ":CONSOLE" in line]
    assert console == []
