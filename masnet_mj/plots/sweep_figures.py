"""Figures of a sweep: per-seed distributions (box and points) of each figure of merit per
scenario and grid point, of the paired ratios, and each figure of merit against a grid key.
:func:`draw_boxes` also draws the reproduction's per-claim figures
(:mod:`masnet_mj.plots.panels`)."""

from __future__ import annotations

import math
from collections import defaultdict
from collections.abc import Sequence
from typing import Any, NamedTuple

import numpy as np
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator

from masnet_mj.plots import style
from masnet_mj.plots.folders import SweepData


class Merit(NamedTuple):
    """How a figure of merit is drawn.

    Attributes:
        title: What it is, in words (the figure's title).
        label: The y-axis label: the quantity and its unit.
        log: Whether it is drawn on a log axis when its values are positive (H1 and H2 span
            decades between policies: consensus's boxes would sit at 0 beside CVT's).
        integer: Whether it is a count (integer ticks).
    """

    title: str
    label: str
    log: bool = False
    integer: bool = False


#: The figures of merit plotted, when ``runs.csv`` has them ("tail mean": the mean over the
#: last 10 % of the run).
MERITS = {
    "h1_tail_mean": Merit("H1 tail mean (coverage)", "H1 [density · m⁴]", log=True),
    "h2_tail_mean": Merit("H2 tail mean (imbalance)", "H2 [(density · m²)²]", log=True),
    "h1_final": Merit("H1 at the end (coverage)", "H1 [density · m⁴]", log=True),
    "h2_final": Merit("H2 at the end (imbalance)", "H2 [(density · m²)²]", log=True),
    "mean_centroid_distance_final": Merit(
        "Distance to the centroids at the end", "mean distance to centroid [m]", log=True
    ),
    "min_pair_distance": Merit(
        "Smallest distance between two robots", "smallest centre distance [m]"
    ),
    "robot_contacts": Merit("Robot-robot contacts", "contacts (physics steps)", integer=True),
    "wall_time_s": Merit("Wall time of a run", "wall time [s]", log=True),
}


def merit(name: str) -> Merit:
    """How ``name`` is drawn: its :data:`MERITS` entry, else its key in words, linear."""
    return MERITS.get(name, Merit(name.replace("_", " "), name.replace("_", " ")))


def spans_decades(values: Sequence[float]) -> bool:
    """True if the positive ``values`` span more than two decades (then a log axis is used)."""
    finite = [v for v in values if math.isfinite(v)]
    return bool(finite) and min(finite) > 0 and max(finite) / min(finite) > 100


def group_label(row: dict[str, Any], keys: Sequence[str]) -> str:
    """``scenario`` and its grid values, e.g. ``paper-static-cvt\\npolicy.encroach_gain=0.5``.

    A key that is empty in the row (a ``--baseline``'s key its policy does not read) is left
    out: the row stands for every value of it.
    """
    shown = [k for k in keys if not _empty(row[k])]
    return "\n".join([str(row["scenario"])] + [f"{k}={_text(row[k])}" for k in shown])


def _empty(value: Any) -> bool:
    return value is None or (isinstance(value, float) and math.isnan(value))


def _text(value: Any) -> str:
    return f"{value:g}" if isinstance(value, float) else str(value)


def box_figure(
    groups: dict[str, list[float]],
    ylabel: str,
    title: str,
    unity: bool,
    log: bool = False,
    integer: bool = False,
) -> Figure:
    """A box per group with its per-seed points jittered on top; a dashed line at 1 if ``unity``.

    A log axis if ``log`` (or the values span decades) and every value is positive; integer
    ticks if ``integer``; metrics that are zero in every run get no axis, but the words.
    """
    fig, (ax,) = style.new_figure((max(6.4, 1.4 * len(groups) + 2), 4.4))
    draw_boxes(ax, groups, unity, log, integer)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    return fig


#: The median line of every box: black, which no group's points are.
MEDIAN = {"color": "k", "linewidth": 1.6}


def draw_boxes(
    ax: Any,
    groups: dict[str, list[float]],
    unity: bool,
    log: bool = False,
    integer: bool = False,
    zero_words: bool = True,
) -> bool:
    """A box per group on ``ax`` and its points, in the group's colour; see :func:`box_figure`.

    Returns:
        False if every value is zero and ``zero_words``: the panel then says so, and has no
        y axis.
    """
    labels = list(groups)
    data = [[v for v in groups[k] if math.isfinite(v)] for k in labels]
    values = [v for group in data for v in group]
    ax.set_xticks(range(1, len(labels) + 1), labels, fontsize=7)
    if zero_words and values and all(v == 0 for v in values):
        # A -0.04 .. 0.04 axis around a row of zeros says nothing that the words do not.
        ax.text(0.5, 0.5, f"all zero ({len(values)} runs)", transform=ax.transAxes,
                ha="center", va="center", fontsize=11)  # fmt: skip
        ax.set_yticks([])
        ax.set_xlim(0.5, len(labels) + 0.5)
        return False
    ax.boxplot(data, showfliers=False, widths=0.5, medianprops=MEDIAN)
    ax.set_xticks(range(1, len(labels) + 1), labels, fontsize=7)  # boxplot numbered them
    jitter = np.random.default_rng(0)  # fixed: the same sweep gives the same figure
    for k, group in enumerate(data, start=1):
        colour = f"C{(k - 1) % 10}"
        ax.scatter(k + jitter.uniform(-0.12, 0.12, len(group)), group, s=14, alpha=0.7,
                   color=colour, zorder=3)  # fmt: skip
    if (log or spans_decades(values)) and values and min(values) > 0:
        style.log_axis(ax)
    elif integer:
        ax.yaxis.set_major_locator(MaxNLocator(integer=True))
    if unity:
        ax.axhline(1.0, color="k", ls="--", lw=0.8)
    return True


def merit_groups(sweep: SweepData, metric: str) -> dict[str, list[float]]:
    """Per-seed values of ``metric`` of the complete runs, by scenario and grid point."""
    keys = sweep.grid_keys()
    groups: dict[str, list[float]] = defaultdict(list)
    for row in sweep.runs:
        if row.get("status", "complete") == "complete" and isinstance(row.get(metric), float):
            groups[group_label(row, keys)].append(row[metric])
    return dict(groups)


def distribution_figures(sweep: SweepData) -> dict[str, Figure]:
    """One box figure per figure of merit (``merit_<name>``) and per paired metric (``ratio_``).

    A ratio that is 0/0 for every seed (a count that is zero in both runs) gets no figure.
    """
    figures = {}
    columns = set(sweep.runs[0]) if sweep.runs else set()
    for metric, how in MERITS.items():
        if metric in columns:
            groups = merit_groups(sweep, metric)
            if groups:
                title = f"{how.title}, over seeds"
                figures[f"merit_{metric}"] = box_figure(
                    groups, how.label, title, unity=False, log=how.log, integer=how.integer
                )
    keys = sweep.grid_keys()
    ratios: dict[str, dict[str, list[float]]] = defaultdict(lambda: defaultdict(list))
    for row in sweep.paired:
        if isinstance(row.get("ratio"), float):
            ratios[str(row["metric"])][group_label(row, keys)].append(row["ratio"])
    for metric, groups in ratios.items():
        values = {v for group in groups.values() for v in group if math.isfinite(v)}
        if not values:
            continue  # 0/0 on every seed: nothing to draw
        if len(values) < 2 and metric not in MERITS:
            continue  # a count the baseline shares (n_robots): its ratio is 1, no figure
        title = f"{merit(metric).title}: run / baseline, paired by seed"
        ylabel = f"{merit(metric).label.split(' [')[0]}, run / baseline [–]"
        figures[f"ratio_{metric}"] = box_figure(dict(groups), ylabel, title, True, log=True)
    return figures


def against_key_figure(sweep: SweepData, key: str) -> Figure:
    """Median and quartiles of each figure of merit against the grid key ``key``, per scenario."""
    metrics = [m for m in MERITS if sweep.runs and m in sweep.runs[0]]
    ncols = min(4, len(metrics))
    nrows = math.ceil(len(metrics) / ncols)
    fig = Figure(figsize=(3.4 * ncols, 3.0 * nrows + 0.6), dpi=style.DPI, layout="constrained")
    others = [k for k in sweep.grid_keys() if k != key]
    for index, metric in enumerate(metrics):
        _against_panel(fig.add_subplot(nrows, ncols, index + 1), sweep, key, others, metric)
    # The scenarios' lines from the first panel that drew them (an all-zero one draws none).
    drawn = [ax.get_legend_handles_labels() for ax in fig.axes]
    handles, labels = next(((h, lab) for h, lab in drawn if h), ([], []))
    if handles:
        fig.legend(handles, labels, loc="outside lower center", ncols=3, fontsize=7)
    fig.suptitle(f"Figures of merit against {key} (median, quartiles over seeds)")
    return fig


def _against_panel(ax: Any, sweep: SweepData, key: str, others: list[str], metric: str) -> None:
    """One panel of :func:`against_key_figure`: ``metric``'s quartiles per scenario."""
    how = MERITS[metric]
    series: dict[str, dict[float, list[float]]] = defaultdict(lambda: defaultdict(list))
    for row in sweep.runs:
        if row.get("status", "complete") == "complete" and isinstance(row.get(metric), float):
            if isinstance(row[key], float) and not _empty(row[key]):
                series[group_label(row, others)][row[key]].append(row[metric])
    quartiles = {
        label: (xs, np.array([np.nanpercentile(points[x], [25, 50, 75]) for x in xs]))
        for label, points in series.items()
        for xs in [sorted(points)]
    }
    values = [v for _, q in quartiles.values() for v in q.ravel() if math.isfinite(v)]
    zero = bool(values) and all(v == 0 for v in values)
    for label, (xs, q) in quartiles.items() if not zero else ():
        ax.errorbar(xs, q[:, 1], yerr=[q[:, 1] - q[:, 0], q[:, 2] - q[:, 1]], marker="o",
                    capsize=3, label=label.replace("\n", ", "))  # fmt: skip
    ax.set_xlabel(key)
    ax.set_ylabel(how.label)
    ax.set_title(how.title, fontsize=9)
    if zero:
        ax.text(0.5, 0.5, "all zero", transform=ax.transAxes, ha="center", va="center")
        xs = [x for points in series.values() for x in points]
        ax.set_xlim(min(xs), max(xs))  # the key's range, as in the other panels
        ax.set_yticks([])
    elif (how.log or spans_decades(values)) and values and min(values) > 0:
        style.log_axis(ax)
    elif how.integer:
        ax.yaxis.set_major_locator(MaxNLocator(integer=True))


def sweep_figures(sweep: SweepData) -> dict[str, Figure]:
    """Every figure of a sweep, by file stem."""
    figures = distribution_figures(sweep)
    for key in sweep.grid_keys():
        distinct = {
            row[key]
            for row in sweep.runs
            if isinstance(row.get(key), float) and not _empty(row[key])
        }
        if len(distinct) > 1:
            figures[f"against_{key}"] = against_key_figure(sweep, key)
    return figures


__all__ = [
    "MERITS",
    "Merit",
    "box_figure",
    "distribution_figures",
    "draw_boxes",
    "merit",
    "spans_decades",
    "sweep_figures",
]
