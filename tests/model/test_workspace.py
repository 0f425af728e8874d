"""Workspace sampling and its plot."""

from __future__ import annotations

import math

import numpy as np
import pytest

from model import law
from model.parameters import DEFAULT_PARAMETERS
from model.workspace import plot_workspace, sample_workspace, summarize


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
