"""Workspace sampling and its plot."""

from __future__ import annotations

import math

import numpy as np
import pytest

from model import law
from model.parameters import DEFAULT_PARAMETERS
from model.workspace import (
    MAX_PLOT_POINTS,
    plot_indices,
    plot_sample,
    plot_workspace,
    reachable_bounds,
    sample_workspace,
    scan_workspace,
    summarize,
)


def test_workspace_extremes_match_closed_form():
    ws = sample_workspace(5)
    assert ws.pressures_kpa.shape == (125, 3) and ws.position_mm.shape == (125, 3)
    top = law.elongation_range_mm(DEFAULT_PARAMETERS.law)[1]
    # Largest bend: one (or two) groups at the top, the rest at 0 -> alpha = 2 dL / (3 R).
    assert float(ws.alpha_rad.max()) == pytest.approx(2 * top / (3 * DEFAULT_PARAMETERS.radius_mm))
    summary = summarize(ws)
    assert summary["samples"] == 125
    assert summary["length_mm_range"] == pytest.approx([75.0, 75.0 + top])
    assert summary["alpha_deg_max"] == pytest.approx(math.degrees(ws.alpha_rad.max()))
    # Every sampled platform lies above the fixed platform.
    assert (ws.position_mm[:, 2] > 0).all()


def test_plot_writes_png(tmp_path):
    out = plot_workspace(sample_workspace(4), tmp_path / "ws.png")
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and out.stat().st_size > 10_000


@pytest.mark.parametrize("n", [1, 500, 3.5])
def test_bad_sample_count(n):
    with pytest.raises(ValueError, match=r"samples_per_group = .* is not allowed"):
        sample_workspace(n)


def test_bad_png_name(tmp_path):
    with pytest.raises(ValueError, match=r"must end in .png"):
        plot_workspace(sample_workspace(2), tmp_path / "ws.jpg")
    assert np.isfinite(sample_workspace(2).theta_rad).all()


def test_chunked_scan_equals_closed_form_and_whole_grid():
    n = 9
    whole = sample_workspace(n, chunk=n**3)
    # 50 does not divide 729: the last chunk is partial; results must not depend on chunking.
    chunked = sample_workspace(n, chunk=50)
    for a, b in zip(whole, chunked, strict=True):
        np.testing.assert_array_equal(a, b)
    # The grid itself, by hand: ij order, group 3 fastest.
    axis = np.linspace(0.0, DEFAULT_PARAMETERS.law.max_pressure_kpa, n)
    np.testing.assert_array_equal(whole.pressures_kpa[1], [0.0, 0.0, axis[1]])
    np.testing.assert_array_equal(whole.pressures_kpa[n], [0.0, axis[1], 0.0])
    scan = scan_workspace(n, chunk=50)
    top = law.elongation_range_mm(DEFAULT_PARAMETERS.law)[1]
    assert scan["samples"] == n**3
    assert scan["alpha_deg_max"] == pytest.approx(
        math.degrees(2 * top / (3 * DEFAULT_PARAMETERS.radius_mm)), rel=1e-12)
    assert scan["length_mm_range"] == pytest.approx([75.0, 75.0 + top], rel=1e-12)
    ref = summarize(whole)
    np.testing.assert_allclose(scan["position_mm_max"], ref["position_mm_max"], rtol=1e-15)
    np.testing.assert_allclose(scan["position_mm_min"], ref["position_mm_min"], rtol=1e-15)
    assert scan["radial_reach_mm"] == ref["radial_reach_mm"]


def test_progress_callback_counts_every_sample():
    calls = []
    scan_workspace(6, chunk=100,
                   progress=lambda stage, done, total, info: calls.append((done, total)))
    assert calls == [(100, 216), (200, 216), (216, 216)]


def test_reachable_bounds_contain_the_workspace_and_are_attained():
    distance, polar = reachable_bounds()
    top = law.elongation_range_mm(DEFAULT_PARAMETERS.law)[1]
    assert distance == pytest.approx(75.0 + top)
    assert polar == pytest.approx(top / (3 * DEFAULT_PARAMETERS.radius_mm))
    ws = sample_workspace(11)
    pos = ws.position_mm
    reach = np.linalg.norm(pos, axis=1)
    angle = np.arctan2(np.hypot(pos[:, 0], pos[:, 1]), pos[:, 2])
    assert (reach <= distance * (1 + 1e-12)).all() and (angle <= polar * (1 + 1e-12)).all()
    assert reach.max() == pytest.approx(distance, rel=1e-12)  # all groups at the top
    assert angle.max() == pytest.approx(polar, rel=1e-12)  # one group at the top


def test_plot_sample_is_a_seeded_subset_of_the_grid():
    n = 30  # 27,000 > MAX_PLOT_POINTS
    drawn = plot_sample(n)
    assert drawn.alpha_rad.size == MAX_PLOT_POINTS
    whole = sample_workspace(n)
    index = plot_indices(n**3)
    assert np.unique(index).size == MAX_PLOT_POINTS
    np.testing.assert_array_equal(drawn.pressures_kpa, whole.pressures_kpa[index])
    np.testing.assert_allclose(drawn.position_mm, whole.position_mm[index], rtol=1e-15)
    np.testing.assert_array_equal(plot_indices(n**3), index)  # same seed, same subset
    assert plot_indices(100).tolist() == list(range(100))


@pytest.mark.parametrize("n", [True, 202, -3])
def test_bad_sample_count_names_the_range(n):
    with pytest.raises(ValueError, match=r"samples_per_group = .* integer in \[2, 201\]"):
        scan_workspace(n)
