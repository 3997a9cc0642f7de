"""Per-seed values of named quantities side by side, with the criteria they are judged by: the
reproduction's per-claim figures (``values_c1.png`` ..., :mod:`masnet_mj.reproduce.report`)."""

from __future__ import annotations

import re
from collections import defaultdict
from typing import Any

from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from masnet_mj.plots import style
from masnet_mj.plots.style import CRITERION_COLOUR, Criterion
from masnet_mj.plots.sweep_figures import MERITS, draw_boxes


def unit_of(name: str) -> str | None:
    """The bracketed end of a quantity's name ("tail speed BA [m/s]" -> "m/s"), or None."""
    found = re.search(r"\[([^\]]+)\]$", name)
    return found.group(1) if found else None


def shared_label(names: list[str]) -> str:
    """The y label of a panel: the one quantity's name, or the words its quantities share
    ("tail speed BA [m/s]", "tail speed complete [m/s]" -> "tail speed [m/s]"); a figure of
    merit's key in it becomes words ("h2_tail_mean" -> "H2 tail mean (imbalance)")."""
    if len(names) == 1:
        label = names[0]
    else:
        common = [w for w in names[0].split() if all(w in other.split() for other in names[1:])]
        label = " ".join(common) or f"[{unit_of(names[0])}]"
    return " ".join(MERITS[w].title if w in MERITS else w for w in label.split())


def quantity_panels_figure(
    quantities: dict[str, list[float]],
    title: str,
    criteria: dict[str, Criterion] | None = None,
) -> Figure:
    """One panel per unit, each a box per quantity of its per-seed values.

    Quantities of different units never share an axis, those of one unit do; one without a
    unit ("idle robots") has its own panel. Each panel's y label names the quantity (or
    what its quantities share) with the unit. A ratio (a name with " / ") is drawn on a log
    axis; integer counts get integer ticks. A quantity's criterion is a dashed line over its
    box, listed in the panel's legend, and always inside the axis.

    Args:
        quantities: Per-seed values by name, the unit bracketed at the end of the name.
        title: The figure's title.
        criteria: The criterion of some quantities, by name.
    """
    criteria = criteria or {}
    panels: dict[str, dict[str, list[float]]] = defaultdict(dict)
    for name, values in quantities.items():
        unit = unit_of(name)
        panels[f"[{unit}]" if unit else name][name] = values
    widths = [len(group) for group in panels.values()]
    fig, axes = style.new_figure((max(4.0, 2.4 * sum(widths) + 1.0), 4.6), ncols=len(panels))
    for ax, group in zip(axes, panels.values(), strict=True):
        _panel(ax, group, criteria)
    fig.suptitle(title)
    return fig


def _panel(ax: Any, group: dict[str, list[float]], criteria: dict[str, Criterion]) -> None:
    names = list(group)
    values = [v for name in names for v in group[name]]
    integer = bool(values) and all(float(v).is_integer() for v in values)
    lines = {k: criteria[name] for k, name in enumerate(names, start=1) if name in criteria}
    # Zeros against a criterion are drawn, not put in words: "0, at least 2" is the point.
    drawn = draw_boxes(ax, group, unity=False, log=all(" / " in n for n in names),
                       integer=integer, zero_words=not lines)  # fmt: skip
    if len(names) == 1:
        ax.set_xticks([])
    ax.set_ylabel(shared_label(names))
    if not drawn:
        return
    for k, (value, _) in lines.items():
        ax.hlines(value, k - 0.4, k + 0.4, colors=CRITERION_COLOUR, linestyles="--", lw=1.4)
    if integer and ax.get_yscale() == "linear":
        # Counts: whole numbers from below the smallest to above the largest value or line.
        marks = values + [c.value for c in lines.values()]
        ax.set_ylim(min(0.0, *marks) - 0.5, max(1.0, *marks) + 0.5)  # 0 and 1 at least
    else:
        for value, _ in lines.values():
            _include(ax, value)
    if lines:
        handles = [Line2D([], [], color=CRITERION_COLOUR, ls="--", label=c.text)
                   for c in lines.values()]  # fmt: skip
        ax.legend(handles=handles, fontsize=7, loc="best")


def _include(ax: Any, value: float) -> None:
    """Widen the y range to hold ``value`` (a criterion far from the seeds' values)."""
    low, high = ax.get_ylim()
    if ax.get_yscale() == "log":
        ax.set_ylim(min(low, value / 1.3), max(high, value * 1.3))
    elif not low <= value <= high:
        pad = 0.05 * (max(high, value) - min(low, value))
        ax.set_ylim(min(low, value - pad), max(high, value + pad))


__all__ = ["Criterion", "quantity_panels_figure", "shared_label", "unit_of"]
