"""Figures of one run's series: H1 and H2, the workloads, the distance to the centroids (Fig. 2).

Each function takes a :class:`~masnet_mj.plots.folders.RunData` and returns a matplotlib
``Figure``; :func:`masnet_mj.plots.figures.plot_folders` saves them.
"""

from __future__ import annotations

from collections.abc import Sequence

import matplotlib
import numpy as np
from matplotlib.cm import ScalarMappable
from matplotlib.colors import Normalize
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
        style.log_axis(ax)
        ax.set_xlabel(TIME_LABEL)
        ax.set_ylabel(f"{name.upper()} {UNITS[name]}")
    ax1.set_title("H1: coverage objective")
    ax2.set_title("H2: workload imbalance")
    fig.suptitle(run.label)
    return fig


def robot_colours(n: int) -> list[tuple[float, float, float, float]]:
    """``n`` distinct RGBA colours, one per robot (or per run of an overlay): tab10 up to 10,
    tab20 up to 20, else ``n`` evenly spaced points of the ``turbo`` map (distinct, but read
    by a colour bar)."""
    if n <= 10:
        return [matplotlib.colormaps["tab10"](k) for k in range(n)]
    if n <= 20:
        # The dark ten first, then their light partners: robot 10 is not robot 0's blue.
        order = [*range(0, 20, 2), *range(1, 20, 2)]
        return [matplotlib.colormaps["tab20"](order[k]) for k in range(n)]
    # Interpolated between the map's 256 entries: sampled directly, 1000 robots would share
    # 256 colours.
    table = matplotlib.colormaps["turbo"](np.arange(256))
    x = np.linspace(0.0, 255.0, n)
    rgba = np.column_stack([np.interp(x, np.arange(256), table[:, c]) for c in range(4)])
    return [(r, g, b, a) for r, g, b, a in rgba]


#: Above this many robots the workloads get a colour bar of robot ids instead of a legend.
LEGEND_LIMIT = 20


def workloads_figure(run: RunData) -> Figure:
    """Each robot's workload (sensed density in its cell) against time, on a log axis.

    Workloads span decades (an idle robot has a thousandth of the busiest one's), which a
    linear axis squashes at 0. Where some workload is exactly 0 (a cleaned gas, an empty
    cell), the axis is symmetric-log: linear below the smallest positive workload, so zeros
    are drawn on the axis's floor rather than left out.
    """
    fig, (ax,) = style.new_figure(style.PANEL)
    t, loads = run.metrics["t"], run.workloads()
    n = loads.shape[1]
    colours = robot_colours(n)
    crowd = n > LEGEND_LIMIT
    for i in range(n):
        # Robots 10-19 of up to 20 dashed as well: a second cue beside the lighter colour.
        ls = "--" if 10 <= i and not crowd else "-"
        alpha = 0.5 if crowd else 1.0
        ax.plot(t, loads[:, i], lw=1.0, color=colours[i], ls=ls, alpha=alpha, label=f"robot {i}")
    if crowd:
        ax.plot(t, np.nanmedian(loads, axis=1), color="k", lw=2.0, label="median")
    positive = loads[np.isfinite(loads) & (loads > 0)]
    if len(positive) and np.nanmin(loads) <= 0:
        # Linear from 0 to the decade below the smallest positive workload, log above.
        floor = 10.0 ** np.floor(np.log10(positive.min()))
        ax.set_yscale("symlog", linthresh=floor, linscale=0.5)
        scale = f" (linear below {floor:.0e})"
    elif len(positive):
        style.log_axis(ax)
        scale = ""
    else:
        scale = " (all zero)"
    ax.set_xlabel(TIME_LABEL)
    ax.set_ylabel(f"workload [density · m²]{scale}")
    ax.set_title(f"Workloads: {run.label}")
    if crowd:
        ax.legend(handles=ax.get_lines()[-1:], loc="lower right", fontsize=7)
        mappable = ScalarMappable(Normalize(-0.5, n - 0.5), matplotlib.colormaps["turbo"])
        fig.colorbar(mappable, ax=ax, label="robot id")
    else:
        # Beside the panel, never over the curves.
        fig.legend(loc="outside right upper", fontsize=7, ncols=1 if n <= 10 else 2)
    return fig


def centroid_distance_figure(run: RunData, criterion: style.Criterion | None = None) -> Figure:
    """Mean distance of the robots to their cells' centroids against time, log y (Fig. 2);
    ``criterion`` (C1's 0.01 m in the reproduction) as a dashed line, always on the axis."""
    fig, (ax,) = style.new_figure(style.PANEL)
    distance = _positive(run.metrics["mean_centroid_distance"])
    ax.plot(run.metrics["t"], distance, color="k", label="mean distance to centroid")
    style.log_axis(ax)
    if criterion is not None:
        ax.axhline(criterion.value, color=style.CRITERION_COLOUR, ls="--", label=criterion.text)
        ax.legend(loc="upper right")
    ax.set_xlabel(TIME_LABEL)
    ax.set_ylabel("mean distance to centroid [m]")
    ax.set_title(f"Convergence to the CVT: {run.label}")
    return fig


def overlay_figure(runs: Sequence[RunData]) -> Figure:
    """H1 and H2 of several runs overlaid against time, log y (Figs. 5, 6)."""
    fig, (ax1, ax2) = style.new_figure(style.WIDE, ncols=2)
    # A colour per run, as per robot: more than ten runs do not repeat the cycle.
    for run, colour in zip(runs, robot_colours(len(runs)), strict=True):
        t = run.metrics["t"]
        ax1.plot(t, _positive(run.metrics["h1"]), lw=1.3, label=run.label, color=colour)
        ax2.plot(t, _positive(run.metrics["h2"]), lw=1.3, label=run.label, color=colour)
    for ax, name in ((ax1, "h1"), (ax2, "h2")):
        style.log_axis(ax)
        ax.set_xlabel(TIME_LABEL)
        ax.set_ylabel(f"{name.upper()} {UNITS[name]}")
        ax.legend(loc="upper right")
    ax1.set_title("H1: coverage objective")
    ax2.set_title("H2: workload imbalance")
    return fig


__all__ = [
    "centroid_distance_figure",
    "objectives_figure",
    "overlay_figure",
    "robot_colours",
    "workloads_figure",
]
