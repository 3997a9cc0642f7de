"""Figures of a sweep: per-seed distributions (box and points) of each figure of merit per
scenario and grid point, of the paired ratios, and each figure of merit against a grid key."""

from __future__ import annotations

import math
import re
from collections import defaultdict
from collections.abc import Sequence
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from masnet_mj.plots import style
from masnet_mj.plots.folders import SweepData

#: The figures of merit plotted, with their units, when ``runs.csv`` has them.
MERITS = {
    "h1_tail_mean": "H1 tail mean [density · m⁴]",
    "h2_tail_mean": "H2 tail mean [(density · m²)²]",
    "h1_final": "H1 final [density · m⁴]",
    "h2_final": "H2 final [(density · m²)²]",
    "mean_centroid_distance_final": "mean distance to centroid [m]",
    "min_pair_distance": "smallest robot distance [m]",
    "robot_contacts": "robot-robot contacts",
    "wall_time_s": "wall time [s]",
}


def spans_decades(values: Sequence[float]) -> bool:
    """True if the positive ``values`` span more than two decades (then a log axis is used)."""
    finite = [v for v in values if math.isfinite(v)]
    return bool(finite) and min(finite) > 0 and max(finite) / min(finite) > 100


def group_label(row: dict[str, Any], keys: Sequence[str]) -> str:
    """``scenario`` and its grid values, e.g. ``paper-static-cvt\\npolicy.encroach_gain=0.5``."""
    return "\n".join([str(row["scenario"])] + [f"{k}={_text(row[k])}" for k in keys])


def _text(value: Any) -> str:
    return f"{value:g}" if isinstance(value, float) else str(value)


def box_figure(groups: dict[str, list[float]], ylabel: str, title: str, unity: bool) -> Figure:
    """A box per group with its per-seed points jittered on top; a dashed line at 1 if ``unity``."""
    fig, (ax,) = style.new_figure((max(6.4, 1.4 * len(groups) + 2), 4.4))
    _boxes(ax, groups, unity)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    return fig


def quantity_panels_figure(quantities: dict[str, list[float]], title: str, unity: bool) -> Figure:
    """One panel per unit, each a box per quantity of its per-seed values: quantities of
    different units never share an axis, those of one unit do. A quantity's unit is the
    bracketed end of its name ("tail speed BA [m/s]"); one without a unit has its own panel,
    labelled by its name. A dashed line at 1 in every panel if ``unity``."""
    panels: dict[str, dict[str, list[float]]] = defaultdict(dict)
    for name, values in quantities.items():
        unit = re.search(r"\[([^\]]+)\]$", name)
        panels[f"[{unit.group(1)}]" if unit else name][name] = values
    widths = [len(group) for group in panels.values()]
    fig, axes = style.new_figure((max(4.0, 2.2 * sum(widths) + 1.0), 4.4), ncols=len(panels))
    for ax, (label, group) in zip(axes, panels.items(), strict=True):
        _boxes(ax, group, unity)
        if len(group) == 1:
            ax.set_xticks([])
        ax.set_ylabel(label)
    fig.suptitle(title)
    return fig


def _boxes(ax: Any, groups: dict[str, list[float]], unity: bool) -> None:
    """A box per group on ``ax`` and its points; a log axis if they span decades."""
    labels = list(groups)
    data = [[v for v in groups[k] if math.isfinite(v)] for k in labels]
    ax.boxplot(data, showfliers=False, widths=0.5)
    ax.set_xticks(range(1, len(labels) + 1), labels, fontsize=7)
    jitter = np.random.default_rng(0)  # fixed: the same sweep gives the same figure
    for k, values in enumerate(data, start=1):
        ax.scatter(k + jitter.uniform(-0.12, 0.12, len(values)), values, s=14, alpha=0.7, zorder=3)
    if spans_decades([v for values in data for v in values]):
        ax.set_yscale("log")
    if unity:
        ax.axhline(1.0, color="k", ls="--", lw=0.8)


def merit_groups(sweep: SweepData, metric: str) -> dict[str, list[float]]:
    """Per-seed values of ``metric`` of the complete runs, by scenario and grid point."""
    keys = sweep.grid_keys()
    groups: dict[str, list[float]] = defaultdict(list)
    for row in sweep.runs:
        if row.get("status", "complete") == "complete" and isinstance(row.get(metric), float):
            groups[group_label(row, keys)].append(row[metric])
    return dict(groups)


def distribution_figures(sweep: SweepData) -> dict[str, Figure]:
    """One box figure per figure of merit (``merit_<name>``) and per paired metric (``ratio_``)."""
    figures = {}
    columns = set(sweep.runs[0]) if sweep.runs else set()
    for metric, label in MERITS.items():
        if metric in columns:
            groups = merit_groups(sweep, metric)
            if groups:
                title = f"{metric} over seeds"
                figures[f"merit_{metric}"] = box_figure(groups, label, title, unity=False)
    keys = sweep.grid_keys()
    ratios: dict[str, dict[str, list[float]]] = defaultdict(lambda: defaultdict(list))
    for row in sweep.paired:
        if isinstance(row.get("ratio"), float):
            ratios[str(row["metric"])][group_label(row, keys)].append(row["ratio"])
    for metric, groups in ratios.items():
        values = {v for group in groups.values() for v in group}
        if len(values) < 2 and metric not in MERITS:
            continue  # a count the baseline shares (n_robots): its ratio is 1, no figure
        title = f"{metric}: run / baseline, paired by seed"
        figures[f"ratio_{metric}"] = box_figure(dict(groups), "ratio [–]", title, unity=True)
    return figures


def against_key_figure(sweep: SweepData, key: str) -> Figure:
    """Median and quartiles of each figure of merit against the grid key ``key``, per scenario."""
    metrics = [m for m in MERITS if sweep.runs and m in sweep.runs[0]]
    ncols = min(4, len(metrics))
    nrows = math.ceil(len(metrics) / ncols)
    fig = Figure(figsize=(3.4 * ncols, 3.0 * nrows), dpi=style.DPI, layout="constrained")
    others = [k for k in sweep.grid_keys() if k != key]
    for index, metric in enumerate(metrics):
        ax = fig.add_subplot(nrows, ncols, index + 1)
        series: dict[str, dict[float, list[float]]] = defaultdict(lambda: defaultdict(list))
        for row in sweep.runs:
            if row.get("status", "complete") == "complete" and isinstance(row.get(metric), float):
                if isinstance(row[key], float):
                    series[group_label(row, others)][row[key]].append(row[metric])
        values: list[float] = []
        for label, points in series.items():
            xs = sorted(points)
            q = np.array([np.nanpercentile(points[x], [25, 50, 75]) for x in xs])
            ax.errorbar(
                xs,
                q[:, 1],
                yerr=[q[:, 1] - q[:, 0], q[:, 2] - q[:, 1]],
                marker="o",
                capsize=3,
                label=label.replace("\n", ", "),
            )
            values += list(q.ravel())
        if spans_decades(values):
            ax.set_yscale("log")
        ax.set_xlabel(key)
        ax.set_ylabel(MERITS[metric])
        ax.set_title(metric, fontsize=9)
    if fig.axes and fig.axes[0].get_legend_handles_labels()[0]:
        fig.axes[0].legend(fontsize=6)
    fig.suptitle(f"Figures of merit against {key} (median, quartiles over seeds)")
    return fig


def sweep_figures(sweep: SweepData) -> dict[str, Figure]:
    """Every figure of a sweep, by file stem."""
    figures = distribution_figures(sweep)
    for key in sweep.grid_keys():
        distinct = {row[key] for row in sweep.runs if isinstance(row.get(key), float)}
        if len(distinct) > 1:
            figures[f"against_{key}"] = against_key_figure(sweep, key)
    return figures


__all__ = ["MERITS", "box_figure", "distribution_figures", "spans_decades", "sweep_figures"]
