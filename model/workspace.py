"""Workspace: sample the box of group pressures, collect reachable attitudes and positions.

A regular grid of ``n`` pressures per group over the law's valid range (``n^3`` samples)
through the forward chain. :func:`plot_workspace` draws it with matplotlib (Agg backend).
"""

from __future__ import annotations

from pathlib import Path
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from model.chain import forward_chain
from model.parameters import DEFAULT_PARAMETERS, RobotParameters

MAX_SAMPLES_PER_GROUP = 201


class Workspace(NamedTuple):
    """Samples (N, ...) of the pressure box and where they take the platform."""

    pressures_kpa: NDArray[np.float64]  # (N, 3)
    theta_rad: NDArray[np.float64]  # (N,)
    alpha_rad: NDArray[np.float64]  # (N,)
    length_mm: NDArray[np.float64]  # (N,)
    position_mm: NDArray[np.float64]  # (N, 3)


def sample_workspace(
    samples_per_group: int = 21, params: RobotParameters = DEFAULT_PARAMETERS
) -> Workspace:
    """Forward chain on a ``samples_per_group^3`` grid over the law's pressure range."""
    n = samples_per_group
    if not (isinstance(n, int) and 2 <= n <= MAX_SAMPLES_PER_GROUP):
        raise ValueError(
            f"samples_per_group = {n!r} is not allowed: integer in [2, {MAX_SAMPLES_PER_GROUP}]"
        )
    axis = np.linspace(params.law.min_pressure_kpa, params.law.max_pressure_kpa, n)
    grid = np.stack(np.meshgrid(axis, axis, axis, indexing="ij"), axis=-1).reshape(-1, 3)
    result = forward_chain(grid, params)
    return Workspace(grid, result.theta_rad, result.alpha_rad, result.length_mm,
                     result.position_mm)


def summarize(workspace: Workspace) -> dict:
    """Ranges of the sampled workspace (degrees and mm), for reports and the CLI."""
    pos = workspace.position_mm
    return {
        "samples": int(workspace.alpha_rad.size),
        "alpha_deg_max": float(np.degrees(workspace.alpha_rad.max())),
        "length_mm_range": [float(workspace.length_mm.min()), float(workspace.length_mm.max())],
        "position_mm_min": pos.min(axis=0),
        "position_mm_max": pos.max(axis=0),
        "radial_reach_mm": float(np.hypot(pos[:, 0], pos[:, 1]).max()),
    }


def plot_workspace(workspace: Workspace, path: str | Path) -> Path:
    """Write a PNG: platform centre positions in 3D and the (theta, alpha) polar map."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    path = Path(path)
    if path.suffix.lower() != ".png":
        raise ValueError(f"--png = {str(path)!r} is not allowed: the file name must end in .png")
    if not path.parent.exists():
        raise ValueError(f"--png = {str(path)!r} is not allowed: folder {path.parent} is missing")
    alpha_deg = np.degrees(workspace.alpha_rad)
    fig = plt.figure(figsize=(11, 5))
    ax3 = fig.add_subplot(1, 2, 1, projection="3d")
    pos = workspace.position_mm
    points = ax3.scatter(pos[:, 0], pos[:, 1], pos[:, 2], c=alpha_deg, s=2, cmap="viridis")
    ax3.set_xlabel("x (mm)")
    ax3.set_ylabel("y (mm)")
    ax3.set_zlabel("z (mm)")
    ax3.set_title("platform centre positions")
    fig.colorbar(points, ax=ax3, shrink=0.6, label="alpha (deg)")
    axp = fig.add_subplot(1, 2, 2, projection="polar")
    lengths = axp.scatter(workspace.theta_rad, alpha_deg, c=workspace.length_mm, s=2,
                          cmap="plasma")
    fig.colorbar(lengths, ax=axp, shrink=0.6, label="central length L (mm)")
    axp.set_title("bending direction theta vs angle alpha (deg)")
    fig.suptitle(f"workspace: {workspace.alpha_rad.size} pressure samples")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
