"""The shipped-case benchmark: a real child process per case, its figures read back from the
case's own summary, its peak memory from the kernel's accounting of that child."""

from __future__ import annotations

import json

import pytest

from validation import case_benchmark


def test_fau_axisym_row_matches_its_summary(tmp_path):
    result = case_benchmark.run_cases(["fau_axisym"], tmp_path)
    (row,) = result["cases"]
    summary = json.loads((tmp_path / "fau_axisym" / "summary.json").read_text())
    assert row["exit_code"] == 0 and row["status"] == "converged"
    assert row["dofs"] == summary["dofs"] > 1000
    assert row["newton_iterations"] == sum(s["newton_iterations"] for s in summary["steps"])
    assert row["s_per_iteration"] == pytest.approx(summary["solve_s"] / row["newton_iterations"])
    assert 0.0 < row["linear_solve_share"] < 1.0
    # a child that imported numpy, scipy, gmsh and scikit-fem: tens of MB at least, and far
    # below the machine's memory (an axisymmetric FAU)
    assert 0.05 < row["peak_memory_gb"] < 4.0
    assert row["wall_s"] >= summary["solve_s"]
    assert row["elongation_mm"] == summary["steps"][-1]["elongation_mm"] > 0
    assert json.loads((tmp_path / "bench.json").read_text())["cases"][0]["case"] == "fau_axisym"
    assert "| fau_axisym |" in case_benchmark.format_table(result)


def test_unknown_case_is_refused_before_any_run(tmp_path):
    with pytest.raises(ValueError, match=r"--cases 'fae_4d' is not allowed: one of .*fae_3d"):
        case_benchmark.run_cases(["fau_axisym", "fae_4d"], tmp_path)
    assert not (tmp_path / "fau_axisym").exists()
