"""Figures of one run's series: H1 and H2, the workloads, the distance to the centroids (Fig. 2).

Each function takes a :class:`~masnet_mj.plots.folders.RunData` and returns a matplotlib
``Figure``; :func:`masnet_mj.plots.figures.plot_folders` saves them.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from matplotlib.figure import Figure

from masnet_mj.plots import style
from masnet_mj.plots.folders import RunData

TIME_LABEL = "time t [s]"
UNITS = {"h1": "[density · m⁴]", "h2": "[(density · m²)²]"}


def _positive(values: np.ndarray) -> np.ndarray:
    # A log axis cannot show 0 or a negative value; they are left out, not clipped.
    return np.where(values > 0, values, np.nan)


def objectives_figure(run: RunData) -> Figure:
    """H1 and H2 against time, log y, one panel each."""
    fig, (ax1, ax2) = style.new_figure(style.WIDE, ncols=2)
    t = run.metrics["t"]
    for ax, name, colour in ((ax1, "h1", style.H1_COLOUR), (ax2, "h2", style.H2_COLOUR)):
        ax.plot(t, _positive(run.metrics[name]), color=colour, lw=1.5)
        ax.set_yscale("log")
        ax.set_xlabel(TIME_LABEL)
        ax.set_ylabel(f"{name.upper()} {UNITS[name]}")
    ax1.set_title("H1: coverage objective")
    ax2.set_title("H2: workload imbalance")
    fig.suptitle(run.label)
    return fig


def workloads_figure(run: RunData) -> Figure:
    """Each robot's workload (sensed density in its cell) against time."""
    fig, (ax,) = style.new_figure(style.PANEL)
    t, loads = run.metrics["t"], run.workloads()
    for i in range(loads.shape[1]):
        ax.plot(t, loads[:, i], lw=1.0, label=f"robot {i}")
    ax.set_xlabel(TIME_LABEL)
    ax.set_ylabel("workload [density · m²]")
    ax.set_title(f"Workloads: {run.label}")
    ax.legend(ncol=4 if loads.shape[1] > 8 else 2, loc="upper right", fontsize=7)
    return fig


def centroid_distance_figure(run: RunData) -> Figure:
    """Mean distance of the robots to their cells' centroids against time, log y (Fig. 2)."""
    fig, (ax,) = style.new_figure(style.PANEL)
    ax.plot(run.metrics["t"], _positive(run.metrics["mean_centroid_distance"]), color="k")
    ax.set_yscale("log")
    ax.set_xlabel(TIME_LABEL)
    ax.set_ylabel("mean distance to centroid [m]")
    ax.set_title(f"Convergence to the CVT: {run.label}")
    return fig


def overlay_figure(runs: Sequence[RunData]) -> Figure:
    """H1 and H2 of several runs overlaid against time, log y (Figs. 5, 6)."""
    fig, (ax1, ax2) = style.new_figure(style.WIDE, ncols=2)
    for run in runs:
        t = run.metrics["t"]
        ax1.plot(t, _positive(run.metrics["h1"]), lw=1.3, label=run.label)
        ax2.plot(t, _positive(run.metrics["h2"]), lw=1.3, label=run.label)
    for ax, name in ((ax1, "h1"), (ax2, "h2")):
        ax.set_yscale("log")
        ax.set_xlabel(TIME_LABEL)
        ax.set_ylabel(f"{name.upper()} {UNITS[name]}")
        ax.legend(loc="upper right")
    ax1.set_title("H1: coverage objective")
    ax2.set_title("H2: workload imbalance")
    return fig


__all__ = ["centroid_distance_figure", "objectives_figure", "overlay_figure", "workloads_figure"]
