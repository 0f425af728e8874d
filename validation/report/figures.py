"""One PNG per quantity (matplotlib, Agg): every source on common axes.

Colour tells the series (one group, two groups, a held pressure, a group set), line style and
marker tell the source: model under the paper's law solid, under the FEA-fitted law dashed,
FEA circles, published experiment black, rig runs squares, the simulated rig hollow
triangles, published claims stars.
"""

from __future__ import annotations

from pathlib import Path

from validation.report.curves import SOURCES, Quantity

_STYLE = {
    "model_paper": {"linestyle": "-", "marker": None, "linewidth": 1.8},
    "model_fea": {"linestyle": "--", "marker": None, "linewidth": 1.8},
    "fea": {"linestyle": ":", "marker": "o", "markersize": 5},
    "experiment": {"linestyle": "-.", "marker": None, "linewidth": 1.4},
    "rig": {"linestyle": "none", "marker": "s", "markersize": 6},
    "simulated_rig": {"linestyle": "none", "marker": "^", "markersize": 7,
                      "markerfacecolor": "none"},
}
_COLORS = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b")
#: Colour per source where a quantity has one series only.
_SOURCE_COLORS = {"model_paper": "#1f77b4", "model_fea": "#ff7f0e", "fea": "#2ca02c",
                  "experiment": "black", "rig": "#d62728", "simulated_rig": "#9467bd"}


def plot_quantity(quantity: Quantity, path: Path, dpi: int = 110) -> Path:
    """Draw ``quantity`` to ``path`` (PNG); returns the path."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    series = sorted({c.series for c in quantity.curves} | {c.series for c in quantity.claims})
    color = {s: _COLORS[k % len(_COLORS)] for k, s in enumerate(series)}
    entries = len(quantity.curves) + len(quantity.claims)
    rows = (entries + 1) // 2
    # the legend goes below the axes, in two columns: inside, a dozen curves hid the data
    fig, ax = plt.subplots(figsize=(7.6, 4.4 + 0.2 * rows))
    try:
        for c in quantity.curves:
            style = dict(_STYLE[c.source])
            col = _SOURCE_COLORS[c.source] if len(series) == 1 else color[c.series]
            if style.get("markerfacecolor") != "none":
                style.setdefault("markerfacecolor", col)
            ax.plot(c.x, c.y, color=col, label=c.label, **style)
        for claim in quantity.claims:
            if claim.x is None:
                ax.axhline(claim.value, color=color[claim.series], linewidth=0.8)
                continue
            ax.plot([claim.x], [claim.value], marker="*", markersize=14, linestyle="none",
                    color=color[claim.series], markeredgecolor="black", label=claim.label)
        ax.set_xlabel(quantity.x_label)
        ax.set_ylabel(quantity.y_label)
        ax.set_title(quantity.title, fontsize=11)
        ax.grid(True, alpha=0.3)
        if entries:
            ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=2,
                      frameon=False)
        else:
            ax.text(0.5, 0.5, "no data", ha="center", va="center", transform=ax.transAxes)
        fig.tight_layout()
        path.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(path, dpi=dpi)
    finally:
        plt.close(fig)
    return path


__all__ = ["SOURCES", "plot_quantity"]
