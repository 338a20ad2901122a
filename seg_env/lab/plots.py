"""Pictures shared by the lab's reports: a bed's frame as PNG, and a one-axes figure finished
and written."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from seg_env import render
from seg_env.codes import SPECIES_VOID


def save_frame(snapshot: dict, path: Path) -> str:
    occupied = np.nonzero(np.asarray(snapshot["species"])[1:-1, 1:-1] > SPECIES_VOID)[0]
    rows = min(snapshot["species"].shape[0], int(occupied.max()) + 7) if occupied.size else None
    render.write_png(path, render.frame(snapshot, scale=4, rows=rows))
    return path.name


def finish_plot(fig: Any, ax: Any, xlabel: str, ylabel: str, title: str, path: Path) -> None:
    """Label a one-axes figure, write it to ``path`` and close it."""
    import matplotlib.pyplot as plt

    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def plot_survival(ax: Any, times: list[int | None], cap: int, label: str, **style: Any) -> None:
    """A Kaplan-Meier curve of T_all (:func:`seg_env.lab.stats.survival`) on ``ax``, censored
    runs marked by a tick at the cap."""
    from seg_env.lab.stats import count_censored, survival

    cycles, values = survival(times, cap)
    (line,) = ax.step(cycles, values, where="post", label=label, **style)
    if count_censored(times):
        ax.plot([cap], [values[-1]], marker="|", markersize=10, color=line.get_color())
