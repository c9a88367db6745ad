"""Shared figure helpers of the run plots (``twin.outputs.plots.figures``, ``twin.outputs.plots.faults``): headless
matplotlib."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

MAX_LEGEND_ENTRIES = 24
"""A legend with more entries than this (a team of dozens) is unreadable and costs more to lay out than the
plot: such axes say how many series they show instead."""


def legend(ax: plt.Axes, **kwargs: object) -> None:
    """The axes' legend, or for more than :data:`MAX_LEGEND_ENTRIES` labelled series a note of their count."""
    entries = len(ax.get_legend_handles_labels()[1])
    if entries <= MAX_LEGEND_ENTRIES:
        ax.legend(**kwargs)
    else:
        ax.text(0.01, 0.98, f"{entries} series", transform=ax.transAxes, va="top", fontsize=8)


def finish_stack(fig: plt.Figure, axes: np.ndarray, ylabels: tuple[str, ...], path: Path, ncol: int = 2) -> Path:
    """Label and grid a column of time-series axes sharing t, put the legend on the top one, save."""
    for ax, label in zip(axes, ylabels):
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    legend(axes[0], fontsize=8, ncol=ncol)
    axes[-1].set_xlabel("t [s]")
    return save(fig, path)


def finish_map(fig: plt.Figure, ax: plt.Axes, title: str, path: Path) -> Path:
    """Label a plan view of the floor (x, y in metres, equal scale), grid, legend and title, save."""
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(alpha=0.3)
    legend(ax, fontsize=8)
    ax.set_title(title)
    return save(fig, path)


def save(fig: plt.Figure, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
