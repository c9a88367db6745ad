"""Shared figure helpers of the run plots (``twin.outputs.plots``, ``twin.outputs.fault_plots``): headless
matplotlib."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def finish_stack(fig: plt.Figure, axes: np.ndarray, ylabels: tuple[str, ...], path: Path, ncol: int = 2) -> Path:
    """Label and grid a column of time-series axes sharing t, put the legend on the top one, save."""
    for ax, label in zip(axes, ylabels):
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8, ncol=ncol)
    axes[-1].set_xlabel("t [s]")
    return save(fig, path)


def finish_map(fig: plt.Figure, ax: plt.Axes, title: str, path: Path) -> Path:
    """Label a plan view of the floor (x, y in metres, equal scale), grid, legend and title, save."""
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(title)
    return save(fig, path)


def save(fig: plt.Figure, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
