"""One look for every figure: sizes, fonts, colours, and saving headless (Agg) to files."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # headless: no display, no GUI toolkit

from typing import Any, NamedTuple

from matplotlib.figure import Figure
from matplotlib.ticker import FuncFormatter

#: Pixels per inch of PNG output.
DPI = 120
#: Figure sizes [inches]: one panel, a row of panels, the square arena.
PANEL = (6.4, 4.0)
WIDE = (12.0, 4.0)
SQUARE = (6.4, 6.0)
#: Output formats ``--format`` accepts.
FORMATS = ("png", "svg", "pdf")

H1_COLOUR = "#1f77b4"
H2_COLOUR = "#d62728"
SOURCE_COLOUR = "#d62728"
ROBOT_COLOUR = "#111111"
LINK_COLOUR = "#2ca02c"
CELL_COLOUR = "#444444"
#: The criterion lines' colour (a claim's threshold).
CRITERION_COLOUR = "#d62728"


class Criterion(NamedTuple):
    """A threshold a quantity is judged against, drawn as a dashed line.

    Attributes:
        value: Where the line is, in the quantity's unit.
        text: What it says, for the legend ("C1: < 0.01 m").
    """

    value: float
    text: str


# The house style, set once for the process when the plots are first imported.
matplotlib.rcParams.update(
    {
        "font.size": 10,
        "axes.titlesize": 11,
        "axes.labelsize": 10,
        "legend.fontsize": 8,
        "axes.grid": True,
        "grid.alpha": 0.3,
        "axes.spines.top": False,
        "axes.spines.right": False,
    }
)


def new_figure(size: tuple[float, float] = PANEL, ncols: int = 1) -> tuple[Figure, list]:
    """A figure with ``ncols`` panels side by side, in the house style; returns (fig, axes).

    A plain :class:`~matplotlib.figure.Figure`, not pyplot's: nothing is kept in a global
    registry, so thousands of figures in one process do not leak.
    """
    fig = Figure(figsize=size, dpi=DPI, layout="constrained")
    axes = [fig.add_subplot(1, ncols, k + 1) for k in range(ncols)]
    return fig, axes


def log_axis(ax: Any) -> None:
    """A log y axis whose tick labels are plain numbers (0.4, 0.006), not 4 × 10⁻¹."""
    ax.set_yscale("log")
    plain = FuncFormatter(lambda value, _: f"{value:g}")
    ax.yaxis.set_major_formatter(plain)
    # Minor ticks get labels only where the axis spans less than a decade (matplotlib's rule).
    ax.yaxis.set_minor_formatter(
        FuncFormatter(lambda value, _: f"{value:g}" if _few_decades(ax) else "")
    )


def _few_decades(ax: Any) -> bool:
    low, high = ax.get_ylim()
    return bool(low > 0 and high / low < 10)


def save(fig: Figure, out: Path, stem: str, formats: Sequence[str] = ("png",)) -> list[Path]:
    """Write ``fig`` as ``out/stem.<format>`` for each format; returns the paths written."""
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for fmt in formats:
        path = out / f"{stem}.{fmt}"
        fig.savefig(path, format=fmt, dpi=DPI)
        paths.append(path)
    return paths


__all__ = [
    "CRITERION_COLOUR",
    "DPI",
    "FORMATS",
    "PANEL",
    "SQUARE",
    "WIDE",
    "Criterion",
    "log_axis",
    "new_figure",
    "save",
]
