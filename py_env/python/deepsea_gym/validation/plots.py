"""The validation report's figures (matplotlib's Agg canvas, as ``deepsea_gym.plots``)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure


def curves(curves: Sequence[dict[str, Any]], path: Path, title: str) -> Path:
    """One panel per curve of the core's format (title, x_label, y_label, log_x, series of label, x, y,
    points): the reference as a line, ours as markers."""
    fig = Figure(figsize=(7.5, 0.8 + 3.6 * len(curves)), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(len(curves), 1, squeeze=False)[:, 0]
    for ax, curve in zip(axes, curves):
        for s in curve["series"]:
            if s["points"]:
                ax.plot(s["x"], s["y"], "o", ms=4, mfc="none", label=s["label"])
            else:
                ax.plot(s["x"], s["y"], "-", lw=1.4, label=s["label"])
        if curve["log_x"]:
            ax.set_xscale("log")
        ax.set_xlabel(curve["x_label"])
        ax.set_ylabel(curve["y_label"])
        ax.set_title(curve["title"])
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize="small")
    fig.suptitle(title)
    fig.savefig(path, dpi=110)
    return path
