"""Plots of results (the only module that imports matplotlib)."""
from __future__ import annotations

from pathlib import Path

import numpy as np

__all__ = ["use_backend", "show", "time_plots", "overlay", "save"]


_SHOW = {"on": False}


def use_backend(show: bool) -> None:
    """Choose an interactive backend only when a window is wanted and a display exists."""
    import os

    import matplotlib
    _SHOW["on"] = bool(show) and bool(os.environ.get("DISPLAY") or os.name == "nt")
    if not _SHOW["on"]:
        matplotlib.use("Agg", force=True)


def show() -> None:
    """Open the figures saved since :func:`use_backend` asked for windows (else nothing)."""
    import matplotlib.pyplot as plt
    if _SHOW["on"]:
        plt.show()


def time_plots(t, panels, title: str = ""):
    """One figure, one axis per panel; a panel is ``(ylabel, {label: series})`` on time t."""
    return overlay([(ylabel, {k: (t, y) for k, y in series.items()}) for ylabel, series in panels],
                   title)


def overlay(panels, title: str = ""):
    """Like :func:`time_plots`, each series with its own time: ``{label: (t, y)}``."""
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(len(panels), 1, figsize=(8, 2.2 * len(panels) + 0.6), sharex=True,
                             squeeze=False)
    for ax, (ylabel, series) in zip(axes[:, 0], panels):
        for label, (t, y) in series.items():
            ax.plot(t, y, label=label, lw=1.2)
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3)
        if len(series) > 1:
            ax.legend(loc="best", fontsize=8)
    axes[-1, 0].set_xlabel("t [s]")
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    return fig


def save(fig, path: Path) -> Path:
    """Write a figure as PNG and close it."""
    import matplotlib.pyplot as plt
    path = Path(path)
    fig.savefig(path, dpi=110)
    if not _SHOW["on"]:
        plt.close(fig)
    return path
