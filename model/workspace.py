"""Workspace: sample the box of group pressures, collect reachable attitudes and positions.

A regular grid of ``n`` pressures per group over the law's valid range (``n^3`` samples)
through the forward chain. The grid is never built whole: samples are generated from their
flat index in chunks of :data:`CHUNK_SAMPLES`, so the temporaries of the chain (rotation
matrices among them) stay bounded whatever ``n``; :func:`scan_workspace` keeps only running
extremes (memory independent of ``n``), :func:`sample_workspace` keeps the per-sample
results. :func:`plot_workspace` draws at most :data:`MAX_PLOT_POINTS` of them (matplotlib,
Agg backend), a seeded random subset, so a 201^3 grid plots in seconds.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from model import law
from model.chain import forward_chain
from model.parameters import DEFAULT_PARAMETERS, RobotParameters

MAX_SAMPLES_PER_GROUP = 201
#: Samples per forward-chain call (about 25 MB of temporaries).
CHUNK_SAMPLES = 100_000
#: Points drawn by :func:`plot_workspace`; more only hides the shape and costs minutes.
MAX_PLOT_POINTS = 20_000

#: ``progress(stage, done, total, info)`` after each chunk (the package-wide convention).
ProgressCallback = Callable[..., None]


class Workspace(NamedTuple):
    """Samples (N, ...) of the pressure box and where they take the platform."""

    pressures_kpa: NDArray[np.float64]  # (N, 3)
    theta_rad: NDArray[np.float64]  # (N,)
    alpha_rad: NDArray[np.float64]  # (N,)
    length_mm: NDArray[np.float64]  # (N,)
    position_mm: NDArray[np.float64]  # (N, 3)


def check_samples(samples_per_group: object, name: str = "samples_per_group") -> int:
    """``samples_per_group`` as an int in [2, MAX_SAMPLES_PER_GROUP], else ``ValueError``."""
    n = samples_per_group
    if isinstance(n, bool) or not (isinstance(n, int) and 2 <= n <= MAX_SAMPLES_PER_GROUP):
        raise ValueError(
            f"{name} = {n!r} is not allowed: integer in [2, {MAX_SAMPLES_PER_GROUP}] "
            f"(n^3 samples, at most {MAX_SAMPLES_PER_GROUP**3:,})"
        )
    return n


def grid_pressures(
    flat_index: NDArray[np.int64], samples_per_group: int, params: RobotParameters
) -> NDArray[np.float64]:
    """Pressures (k, 3) in kPa of grid samples by flat index (ij order, group 3 fastest)."""
    axis = np.linspace(params.law.min_pressure_kpa, params.law.max_pressure_kpa,
                       samples_per_group)
    n = samples_per_group
    return np.stack([axis[i] for i in np.unravel_index(flat_index, (n, n, n))], axis=-1)


def _chunks(
    samples_per_group: int, params: RobotParameters, chunk: int,
    progress: ProgressCallback | None,
) -> Iterator[Workspace]:
    n = check_samples(samples_per_group)
    total = n**3
    for start in range(0, total, chunk):
        pressures = grid_pressures(np.arange(start, min(start + chunk, total)), n, params)
        r = forward_chain(pressures, params)
        yield Workspace(pressures, r.theta_rad, r.alpha_rad, r.length_mm, r.position_mm)
        if progress is not None:
            progress("workspace", min(start + chunk, total), total, "samples")


def sample_workspace(
    samples_per_group: int = 21, params: RobotParameters = DEFAULT_PARAMETERS,
    chunk: int = CHUNK_SAMPLES, progress: ProgressCallback | None = None,
) -> Workspace:
    """Forward chain on a ``samples_per_group^3`` grid over the law's pressure range.

    Keeps 9 floats per sample (72 bytes; 580 MB at n = 201): use :func:`scan_workspace` for
    the ranges alone.
    """
    parts = list(_chunks(samples_per_group, params, chunk, progress))
    return Workspace(*(np.concatenate(field) for field in zip(*parts, strict=True)))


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


def scan_workspace(
    samples_per_group: int = 21, params: RobotParameters = DEFAULT_PARAMETERS,
    chunk: int = CHUNK_SAMPLES, progress: ProgressCallback | None = None,
) -> dict:
    """:func:`summarize` of the ``samples_per_group^3`` grid, in memory bounded by ``chunk``."""
    merged: dict | None = None
    for part in _chunks(samples_per_group, params, chunk, progress):
        s = summarize(part)
        if merged is None:
            merged = s
            continue
        merged = {
            "samples": merged["samples"] + s["samples"],
            "alpha_deg_max": max(merged["alpha_deg_max"], s["alpha_deg_max"]),
            "length_mm_range": [min(merged["length_mm_range"][0], s["length_mm_range"][0]),
                                max(merged["length_mm_range"][1], s["length_mm_range"][1])],
            "position_mm_min": np.minimum(merged["position_mm_min"], s["position_mm_min"]),
            "position_mm_max": np.maximum(merged["position_mm_max"], s["position_mm_max"]),
            "radial_reach_mm": max(merged["radial_reach_mm"], s["radial_reach_mm"]),
        }
    assert merged is not None  # check_samples guarantees >= 8 samples
    return merged


def plot_indices(total: int, max_points: int = MAX_PLOT_POINTS, seed: int = 0) -> NDArray:
    """Sorted flat indices of the samples to draw: all, or a seeded random ``max_points``."""
    if total <= max_points:
        return np.arange(total)
    return np.sort(np.random.default_rng(seed).choice(total, max_points, replace=False))


def plot_sample(
    samples_per_group: int, params: RobotParameters = DEFAULT_PARAMETERS,
    max_points: int = MAX_PLOT_POINTS, seed: int = 0,
) -> Workspace:
    """The grid samples :func:`plot_workspace` would draw, computed without the rest."""
    n = check_samples(samples_per_group)
    pressures = grid_pressures(plot_indices(n**3, max_points, seed), n, params)
    r = forward_chain(pressures, params)
    return Workspace(pressures, r.theta_rad, r.alpha_rad, r.length_mm, r.position_mm)


def reachable_bounds(params: RobotParameters = DEFAULT_PARAMETERS) -> tuple[float, float]:
    """Necessary bounds on reachable platform centres: (max distance mm, max polar angle rad).

    Every FAE elongation lies in the law's range ``[y_lo, y_hi]``, so the central length is at
    most ``L_max = rest + y_hi`` and, from eqs. (1)-(3) (``R alpha`` is at most
    ``2 (y_hi - y_lo) / 3``, one or two groups at the top and the rest at the bottom), the bend
    is at most ``alpha_max = 2 (y_hi - y_lo) / (3 R)``. A chord is never longer than its arc and
    makes the angle ``alpha / 2`` with the z axis, hence ``|p| <= L_max`` and
    ``angle(p, z) <= alpha_max / 2``. Targets inside may still be infeasible (the inverse
    chain then says why); targets outside are unreachable.
    """
    y_lo, y_hi = law.elongation_range_mm(params.law)
    alpha_max = 2.0 * (y_hi - y_lo) / (3.0 * params.radius_mm)
    return params.fae_rest_length_mm + y_hi, min(0.5 * alpha_max, math.pi)


def plot_workspace(workspace: Workspace, path: str | Path, max_points: int = MAX_PLOT_POINTS,
                   total_samples: int | None = None) -> Path:
    """Write a PNG: platform centre positions in 3D and the (theta, alpha) polar map.

    At most ``max_points`` samples are drawn (:func:`plot_indices`); ``total_samples`` is the
    size of the grid they were taken from, for the title (default: the workspace's size).
    """
    path = Path(path)
    if path.suffix.lower() != ".png":
        raise ValueError(f"path = {str(path)!r} is not allowed: the file name must end in .png")
    if not path.parent.exists():
        raise ValueError(f"path = {str(path)!r} is not allowed: folder {path.parent} is missing")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    total = workspace.alpha_rad.size if total_samples is None else total_samples
    keep = plot_indices(workspace.alpha_rad.size, max_points)
    theta, alpha_deg = workspace.theta_rad[keep], np.degrees(workspace.alpha_rad[keep])
    pos, length = workspace.position_mm[keep], workspace.length_mm[keep]
    fig = plt.figure(figsize=(11, 5))
    ax3 = fig.add_subplot(1, 2, 1, projection="3d")
    points = ax3.scatter(pos[:, 0], pos[:, 1], pos[:, 2], c=alpha_deg, s=2, cmap="viridis")
    ax3.set_xlabel("x (mm)")
    ax3.set_ylabel("y (mm)")
    ax3.set_zlabel("z (mm)")
    ax3.set_title("platform centre positions")
    fig.colorbar(points, ax=ax3, shrink=0.6, label="alpha (deg)")
    axp = fig.add_subplot(1, 2, 2, projection="polar")
    lengths = axp.scatter(theta, alpha_deg, c=length, s=2, cmap="plasma")
    fig.colorbar(lengths, ax=axp, shrink=0.6, label="central length L (mm)")
    axp.set_title("bending direction theta vs angle alpha (deg)")
    fig.suptitle(f"workspace: {total:,} pressure samples ({keep.size:,} drawn)")
    fig.tight_layout(rect=(0.0, 0.0, 1.0, 0.94))  # leave the suptitle its own band
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
