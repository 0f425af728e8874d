"""Each scalar metric against each parameter, and a response surface for two parameters."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

#: Metrics that are bookkeeping, not design responses.
_NOT_PLOTTED = {"steps", "dofs", "newton_iterations", "converged"}


def _numeric(rows: list[dict[str, Any]], name: str, where: str) -> np.ndarray:
    return np.array([float(r[where].get(name)) if isinstance(r[where].get(name), int | float)
                     and not isinstance(r[where].get(name), bool) else np.nan for r in rows])


def plot_study(rows: list[dict[str, Any]], out_dir: str | Path) -> list[Path]:
    """PNG files: ``metrics_vs_parameters.png`` and, for two numeric parameters,
    ``surface_<metric>.png`` per metric (tricontour of the points)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    done = [r for r in rows if r["metrics"]]
    if not done:
        return []
    params = [k for k in done[0]["params"]
              if np.isfinite(_numeric(done, k, "params")).any()]
    metrics = sorted({k for r in done for k, v in r["metrics"].items()
                      if isinstance(v, int | float) and not isinstance(v, bool)}
                     - _NOT_PLOTTED)
    files: list[Path] = []
    if params and metrics:
        fig, axes = plt.subplots(len(metrics), len(params), squeeze=False,
                                 figsize=(3.2 * len(params), 2.4 * len(metrics)))
        ok = np.array([r["status"] == "done" for r in done])
        for i, m in enumerate(metrics):
            y = _numeric(done, m, "metrics")
            for j, p in enumerate(params):
                x = _numeric(done, p, "params")
                ax = axes[i][j]
                ax.plot(x[ok], y[ok], "o", ms=4, label="done")
                if (~ok).any():
                    ax.plot(x[~ok], y[~ok], "x", color="tab:red", label="failed")
                if i == len(metrics) - 1:
                    ax.set_xlabel(p.split(".")[-1], fontsize=8)
                if j == 0:
                    ax.set_ylabel(m, fontsize=7)
                ax.tick_params(labelsize=7)
        fig.tight_layout()
        path = out / "metrics_vs_parameters.png"
        fig.savefig(path, dpi=90)
        plt.close(fig)
        files.append(path)
    if len(params) == 2:
        x, y = (_numeric(done, p, "params") for p in params)
        for m in metrics:
            z = _numeric(done, m, "metrics")
            good = np.isfinite(x) & np.isfinite(y) & np.isfinite(z)
            distinct = len({(a, b) for a, b in zip(x[good], y[good], strict=True)})
            if distinct < 3 or np.ptp(x[good]) == 0 or np.ptp(y[good]) == 0:
                continue
            fig, ax = plt.subplots(figsize=(4.5, 3.6))
            try:
                cs = ax.tricontourf(x[good], y[good], z[good], levels=12)
                fig.colorbar(cs, ax=ax, label=m)
            except (ValueError, RuntimeError):  # collinear points: no triangulation
                plt.close(fig)
                continue
            ax.plot(x[good], y[good], "k.", ms=3)
            ax.set_xlabel(params[0])
            ax.set_ylabel(params[1])
            fig.tight_layout()
            path = out / f"surface_{m}.png"
            fig.savefig(path, dpi=90)
            plt.close(fig)
            files.append(path)
    return files
