"""``pasoro report --fea-results DIR``: ``pasoro fea run`` output folders (summary.json) are
matched to the report's cases by their recorded case path, used instead of the cache or a run
with status ``given`` and their folder as provenance, flagged when their case text is not the
shipped one, used for their converged steps when partial; bad folders are refused before any
work. No FEA is solved: the summaries are written here."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from validation import fea_results
from validation.cli import build_parser, run
from validation.report import build, fea_source
from validation.shipped_cases import CASES_DIR

SHIPPED = "validation/cases/robot_one_group.toml"


def _step(p1: float, alpha_deg: float, theta_deg: float = 0.0) -> dict:
    """A robot step as ``pasoro fea run`` writes it (tests/validation/test_report_core.py's
    ``_robot_step`` layout): cavity pressures by name, the pose of ``platform_moving``."""
    a = math.radians(alpha_deg)
    rot = [[math.cos(a), 0.0, math.sin(a)], [0.0, 1.0, 0.0], [-math.sin(a), 0.0, math.cos(a)]]
    p = (p1, 0.0, 0.0)
    cavities = {f"cavity_E{g}_L{j}": p[g - 1] for g in (1, 2, 3) for j in (1, 2, 3)}
    return {"pressure_kpa": cavities, "rigid_bodies": {"platform_moving": {
        "alpha_deg": alpha_deg, "theta_deg": theta_deg, "rotation_matrix": rot,
        "force_n": [0.0, 0.0, 0.0]}}}


def _run_folder(folder: Path, case: str = SHIPPED, status: str = "converged",
                levels=(10.0, 20.0, 30.0), **extra) -> Path:
    """A fake ``pasoro fea run CASE --out folder`` output: summary.json (and a VTU name)."""
    folder.mkdir(parents=True)
    summary = {"case": case, "geometry": "mesh", "analysis": "3d", "status": status,
               "converged": status == "converged",
               "message": "converged" if status == "converged" else "interrupted after "
               f"{len(levels)} converged steps", "dofs": 1234, "wall_s": 42.0,
               "steps": [_step(p, 1.5 * p) for p in levels]} | extra
    (folder / "summary.json").write_text(json.dumps(summary))
    return folder


def test_a_run_folder_is_given_for_its_case_with_its_folder(tmp_path):
    results = tmp_path / "results"
    folder = _run_folder(results / "one")
    _run_folder(results / "cyl", case="fea/examples/thick_cylinder.toml")  # not a report case
    (results / "notes.json").write_text("[1, 2]")  # other JSON in the tree: passed over
    (results / "broken.json").write_text("{")
    given = fea_source.given_results([results])
    assert list(given) == ["robot_one_group"]
    r = given["robot_one_group"]
    assert r.status == "given" and r.available and not r.partial
    assert r.provenance == str(folder) and r.out_dir == folder
    assert r.case_path == SHIPPED
    # pasoro fea run's summary records only the case path: the result is taken as given
    assert r.case_match == "unchecked" and "taken as given" in r.reason
    row = r.as_dict()
    assert row["status"] == "given" and row["provenance"] == str(folder)
    assert row["result_dir"] == str(folder) and row["steps"] == 3
    assert fea_source.robot_attitudes(r)["alpha_deg"].tolist() == [15.0, 30.0, 45.0]


def test_the_discovery_is_the_one_verify_uses(tmp_path):
    folder = _run_folder(tmp_path / "one")
    (tmp_path / "plain.json").write_text(json.dumps({"case": "x", "pressures_kpa": []}))
    found = fea_results.json_objects(tmp_path)
    assert [f.path.name for f in found] == ["summary.json", "plain.json"]
    (summary,) = fea_results.run_summaries(tmp_path)
    assert summary.case_name == "robot_one_group" and summary.folder == folder


def test_several_folders_and_repeated_flags_parse_into_one_list():
    args = build_parser().parse_args(["report", "--out", "r", "--fea-results", "a", "b",
                                      "--fea-results", "c"])
    assert args.fea_results == ["a", "b", "c"]
    assert build_parser().parse_args(["report", "--out", "r"]).fea_results is None


def test_given_result_replaces_the_cache_and_without_it_nothing_changes(tmp_path):
    given = fea_source.given_results([_run_folder(tmp_path / "one").parent])
    plain = build.ReportOptions(out_dir=tmp_path / "r", fea=False)
    with_given = build.ReportOptions(out_dir=tmp_path / "r", fea=False, given_fea=given)
    without = build.gather_fea(plain, build._quiet)
    assert {r.status for r in without.values()} == {"skipped"}
    assert not build.given_notes(without)
    out = build.gather_fea(with_given, build._quiet)
    assert out["robot_one_group"] is given["robot_one_group"]
    assert {n: r.status for n, r in out.items() if n != "robot_one_group"} == {
        n: r.status for n, r in without.items() if n != "robot_one_group"}
    (note,) = build.given_notes(out)
    assert "--fea-results" in note and str(tmp_path / "one") in note


def test_curves_of_a_given_result_name_it_and_its_folder(tmp_path):
    folder = _run_folder(tmp_path / "one")
    given = fea_source.given_results([tmp_path])
    qa, qt, _ = build.bending_quantities(given, None, [], quick=False)
    (curve,) = [c for c in qa.curves if c.source == "fea"]
    assert curve.label == "FEA (robot_one_group, given), one group"
    assert str(folder) in curve.provenance and "taken as given" in curve.provenance
    assert any(str(folder) in n and "--fea-results" in n for n in qa.notes)
    (theta,) = [c for c in qt.curves if c.source == "fea"]
    assert theta.label == curve.label and theta.provenance == curve.provenance
    # the same numbers from the cache keep the labels and provenance they had
    cached = fea_source.FeaResult("robot_one_group", "cached", case_path=SHIPPED,
                                  summary=given["robot_one_group"].summary)
    qa, _, _ = build.bending_quantities({"robot_one_group": cached}, None, [], quick=False)
    (curve,) = [c for c in qa.curves if c.source == "fea"]
    assert curve.label == "FEA (robot_one_group), one group"
    assert curve.provenance == f"{SHIPPED}: platform_moving pose"
    assert not any("--fea-results" in n for n in qa.notes)


def test_a_stopped_run_is_used_for_its_converged_steps(tmp_path):
    _run_folder(tmp_path / "one", status="stopped", levels=(10.0, 20.0))
    r = fea_source.given_results([tmp_path])["robot_one_group"]
    assert r.available and r.partial
    assert "partial: run status 'stopped'" in r.reason and "2 converged steps" in r.reason
    qa, _, _ = build.bending_quantities({"robot_one_group": r}, None, [], quick=False)
    (curve,) = [c for c in qa.curves if c.source == "fea"]
    assert curve.label == "FEA (robot_one_group, given), converged to 20 kPa, one group"
    assert curve.x.tolist() == [0.0, 10.0, 20.0]
    assert "partial (stopped)" in curve.provenance
    assert any("partial" in n for n in qa.notes)


def test_a_result_of_another_case_text_is_flagged(tmp_path):
    copy = tmp_path / "mine" / "robot_one_group.toml"  # the user's edited copy
    copy.parent.mkdir()
    copy.write_text((CASES_DIR / "robot_one_group.toml").read_text() + "\n# edited\n")
    _run_folder(tmp_path / "results" / "one", case=str(copy))
    r = fea_source.given_results([tmp_path / "results"])["robot_one_group"]
    assert r.case_match == "differs" and "CASE DIFFERS" in r.reason and str(copy) in r.reason
    qa, _, _ = build.bending_quantities({"robot_one_group": r}, None, [], quick=False)
    (curve,) = [c for c in qa.curves if c.source == "fea"]
    assert "case differs" in curve.label and "CASE DIFFERS" in curve.provenance


@pytest.mark.parametrize("same", [True, False])
def test_a_recorded_case_hash_is_compared(tmp_path, same):
    sha = fea_source.sha256_file(CASES_DIR / "robot_one_group.toml") if same else "ab" * 32
    _run_folder(tmp_path / "one", case_sha256=sha)
    r = fea_source.given_results([tmp_path])["robot_one_group"]
    assert r.case_match == ("same" if same else "differs")
    assert r.case_sha256 == sha


def test_the_page_and_report_json_show_given_and_flag_a_different_case(tmp_path):
    """One quick report (no solve, no rig, no renders: about 3 s) with a given result."""
    copy = tmp_path / "mine" / "robot_one_group.toml"
    copy.parent.mkdir()
    copy.write_text("# not the shipped case\n")
    folder = _run_folder(tmp_path / "results" / "one", case=str(copy))
    given = fea_source.given_results([tmp_path / "results"])
    result = build.build_report(build.ReportOptions(
        out_dir=tmp_path / "r", quick=True, fea=False, simulate_rig=False, renders=False,
        given_fea=given))
    data = json.loads(result.json.read_text())
    (row,) = [r for r in data["fea"] if r["name"] == "robot_one_group"]
    assert row["status"] == "given" and row["provenance"] == str(folder)
    assert row["case_match"] == "differs" and "CASE DIFFERS" in row["reason"]
    assert any(str(folder) in n for n in data["mode_notes"])
    bending = next(q for q in data["quantities"] if q["key"] == "bending")
    (curve,) = [c for c in bending["curves"] if c["source"] == "fea"]
    assert str(folder) in curve["provenance"]
    text = result.html.read_text()
    assert "given result (folder)" in text and str(folder) in text
    assert "is not of the shipped case" in text


def test_bad_folders_are_refused_naming_the_flag(tmp_path):
    with pytest.raises(ValueError, match=r"--fea-results = '.*nowhere' is not allowed: no such "
                                         r"directory; expected .*summary\.json"):
        fea_source.given_results([tmp_path / "nowhere"])
    (tmp_path / "empty").mkdir()
    with pytest.raises(ValueError, match=r"--fea-results = .*empty.*no run summary"):
        fea_source.given_results([tmp_path / "empty"])
    _run_folder(tmp_path / "cyl" / "a", case="fea/examples/thick_cylinder.toml")
    with pytest.raises(ValueError, match=r"only run summaries of other cases \(thick_cylinder\)"):
        fea_source.given_results([tmp_path / "cyl"])
    _run_folder(tmp_path / "two" / "a")
    _run_folder(tmp_path / "two" / "b")
    with pytest.raises(ValueError, match="two results of robot_one_group"):
        fea_source.given_results([tmp_path / "two"])


def test_cli_refuses_a_missing_folder_before_any_work(tmp_path, capsys):
    out = tmp_path / "r"
    missing = tmp_path / "nowhere"
    assert run(["report", "--out", str(out), "--fea-results", str(missing)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("pasoro: error: --fea-results = ") and str(missing) in err
    assert "no such directory" in err and "summary.json" in err
    assert not out.exists()  # refused before the output folder or any FEA
    (tmp_path / "empty").mkdir()
    assert run(["report", "--out", str(out), "--fea-results", str(tmp_path / "empty")]) == 2
    assert "no run summary" in capsys.readouterr().err and not out.exists()


def test_cli_hands_the_given_results_to_the_report(tmp_path, monkeypatch, capsys):
    """The flag's folders reach ``ReportOptions.given_fea`` (the build itself replaced)."""
    import validation.report as report_pkg

    folder = _run_folder(tmp_path / "results" / "one")
    seen = {}

    def fake_build(opts, progress=None):
        seen["opts"] = opts
        rows = [r.as_dict() for r in (opts.given_fea or {}).values()]
        rep = {"mode": "quick", "wall_s": 0.0, "fea": rows, "fea_law": None,
               "rig": {"runs": []}, "quantities": []}
        return build.ReportResult(tmp_path / "i.html", tmp_path / "r.json", [], rep)

    monkeypatch.setattr(report_pkg, "build_report", fake_build)
    argv = ["report", "--out", str(tmp_path / "r"), "--quick", "--no-progress", "--json"]
    assert run([*argv, "--fea-results", str(tmp_path / "results")]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["fea_given"] == {"robot_one_group": str(folder)}
    assert out["fea"]["robot_one_group"].startswith("given (taken as given")
    assert seen["opts"].given_fea["robot_one_group"].provenance == str(folder)
    assert run(argv) == 0  # without the flag: no given results, no fea_given key
    assert seen["opts"].given_fea is None and "fea_given" not in json.loads(
        capsys.readouterr().out)


def test_case_equals_dir_names_the_case_of_an_edited_copy(tmp_path):
    """A run of a scratch copy (its recorded case stem is not a report case) is given as
    CASE=DIR; its recorded hash is then checked against the shipped CASE, and differs."""
    import hashlib

    folder = _run_folder(tmp_path / "r1c", case="scratch/r1c.toml",
                         case_sha256=hashlib.sha256(b"an edited copy").hexdigest())
    with pytest.raises(ValueError, match=r"only run summaries of other cases \(r1c\)"):
        fea_source.given_results([folder])
    given = fea_source.given_results([f"robot_one_group={folder}"])
    r = given["robot_one_group"]
    assert r.status == "given" and r.provenance == str(folder)
    assert r.case_match == "differs" and "CASE DIFFERS" in r.case_check
    with pytest.raises(ValueError, match=r"'robot_nine' is not one of the report's cases"):
        fea_source.given_results([f"robot_nine={folder}"])
    _run_folder(tmp_path / "two" / "a")
    _run_folder(tmp_path / "two" / "b")
    with pytest.raises(ValueError, match="2 run summaries in it; CASE=DIR takes a folder with "
                                         "exactly one"):
        fea_source.given_results([f"robot_one_group={tmp_path / 'two'}"])
