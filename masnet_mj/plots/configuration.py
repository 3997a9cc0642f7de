"""The final configuration of a run (Figs. 3, 4, 7, 8): the run's gas density at the last tick,
the sensors' threshold contour, the robots' exact Voronoi cells, the sources, the robots, their
paths and ids, the eternal links.

The density drawn is the one the run had at the figure's time (``field`` in
``trajectories.npz``: an evolving gas as the robots left it, each source with its own
amplitude and decay), on a colour scale from 0 to the larger of its first and last peaks, so
that a cleaned field reads pale instead of being stretched back to full colour.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from masnet_mj.field import density
from masnet_mj.output.trajectories import lattice_axis
from masnet_mj.plots import style
from masnet_mj.plots.folders import RunData
from masnet_mj.voronoi import bounded_voronoi

#: Above this many robots their ids and the eternal links are not drawn: they would cover the
#: arena in a blob (a swarm's links are a mesh of hundreds of lines).
LABEL_LIMIT = 30


class FieldImage(NamedTuple):
    """The density a figure draws.

    Attributes:
        axis: The lattice's centres along x and y. Shape (G,) [m].
        phi: The density, row = y. Shape (G, G) [density].
        peak: The top of the colour scale [density]: the larger of the first and last peaks.
        time: When the run had this density [s].
    """

    axis: np.ndarray
    phi: np.ndarray
    peak: float
    time: float


def field_image(run: RunData) -> FieldImage | None:
    """The run's density at its last observed tick, or None if the folder cannot tell it.

    A folder written before the field images were kept has none: its analytic field is
    recomputed (each source with its own amplitude and decay, at its last position); an
    evolving gas cannot be, and gets None rather than its initial state drawn as the last.
    """
    traj = run.trajectories
    size = run.scenario.arena_size
    if "field" in traj:
        images = traj["field"].astype(float)
        # A diverged run's overflowing density is inf: left blank (NaN), out of the scale.
        images[~np.isfinite(images)] = np.nan
        finite = images[np.isfinite(images)]
        return FieldImage(
            lattice_axis(size, images.shape[-1]),
            images[-1],
            float(finite.max()) if len(finite) else 0.0,
            float(traj["field_t"][-1]),
        )
    scenario = run.scenario
    if scenario.gas.model != "analytic" or len(traj["t"]) == 0:
        return None
    axis = lattice_axis(size)
    xx, yy = np.meshgrid(axis, axis)
    phi = density(
        np.column_stack([xx.ravel(), yy.ravel()]),
        traj["sources"][-1].astype(float),
        np.array(scenario.source_amplitudes(), dtype=float),
        np.array(scenario.source_decays(), dtype=float),
    ).reshape(len(axis), len(axis))
    return FieldImage(axis, phi, float(phi.max()), float(traj["t"][-1]))


def configuration_figure(run: RunData) -> Figure:
    """The arena at the last observed tick, with the robots' paths since the start."""
    fig, (ax,) = style.new_figure(style.SQUARE)
    traj = run.trajectories
    size = run.scenario.arena_size
    positions, sources = traj["positions"].astype(float), traj["sources"].astype(float)
    final, final_sources = positions[-1], sources[-1]
    n = positions.shape[1]
    crowd = n > LABEL_LIMIT
    handles = _draw_field(fig, ax, run, size)
    for cell in bounded_voronoi(final, size).cells:
        closed = np.vstack([cell, cell[:1]])
        ax.plot(closed[:, 0], closed[:, 1], color=style.CELL_COLOUR, lw=0.5 if crowd else 0.8)
    handles.append(Line2D([], [], color=style.CELL_COLOUR, label="Voronoi cells"))
    path_width = 0.4 if crowd else 0.7
    for i in range(n):
        ax.plot(positions[:, i, 0], positions[:, i, 1], lw=path_width, alpha=0.6, color=PATH)
    handles.append(Line2D([], [], color=PATH, alpha=0.6, label="robot paths"))
    for j in range(sources.shape[1]):
        ax.plot(sources[:, j, 0], sources[:, j, 1], lw=0.7, color=style.SOURCE_COLOUR, alpha=0.6)
    links = traj["eternal_links"]
    if len(links) and not crowd:
        for a, b in links:
            ax.plot(final[[a, b], 0], final[[a, b], 1], color=style.LINK_COLOUR, lw=1.0, alpha=0.8)
        handles.append(Line2D([], [], color=style.LINK_COLOUR, label="eternal links"))
    ax.scatter(
        final_sources[:, 0],
        final_sources[:, 1],
        marker="*",
        s=160,
        color=style.SOURCE_COLOUR,
        edgecolor="k",
        zorder=5,
    )
    star = Line2D([], [], marker="*", ls="", color=style.SOURCE_COLOUR, mec="k", ms=10)
    star.set_label("sources")
    handles.append(star)
    ax.scatter(final[:, 0], final[:, 1], s=10 if crowd else 28, color=style.ROBOT_COLOUR, zorder=6)
    handles.append(Line2D([], [], marker="o", ls="", color=style.ROBOT_COLOUR, label="robots"))
    if crowd:
        omitted = "ids and eternal links" if len(links) else "ids"
        handles.append(Line2D([], [], ls="", label=f"({omitted} not drawn above {LABEL_LIMIT})"))
    else:
        for i, (x, y) in enumerate(final):
            ax.annotate(str(i), (x, y), xytext=(3, 3), textcoords="offset points", fontsize=7)
    # Below the arena, never over it: a legend inside covers robots in some corner.
    fig.legend(handles=handles, loc="outside lower center", ncols=3, fontsize=7, frameon=False)
    ax.set_xlim(0, size)
    ax.set_ylim(0, size)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(f"Final configuration at t = {traj['t'][-1]:.1f} s: {run.label}")
    return fig


#: The robots' paths.
PATH = "tab:blue"
#: The threshold contour.
CONTOUR = "tab:orange"


def _draw_field(fig: Figure, ax: Any, run: RunData, size: float) -> list[Line2D]:
    """The density and its threshold contour on ``ax``; returns their legend entries."""
    image = field_image(run)
    if image is None:
        ax.text(
            0.5, 0.02, "gas density not recorded in this folder", transform=ax.transAxes,
            ha="center", fontsize=7,
        )  # fmt: skip
        return []
    # An empty field (all clean) still gets a scale: 0 .. 1 instead of 0 .. 0.
    peak = image.peak if image.peak > 0 else 1.0
    drawn = ax.imshow(
        image.phi,
        origin="lower",
        extent=(0, size, 0, size),
        cmap="YlOrBr",
        interpolation="bilinear",
        vmin=0.0,
        vmax=peak,
    )
    fig.colorbar(drawn, ax=ax, shrink=0.8, label="gas density φ(q) [density]")
    s0 = run.scenario.field.threshold
    # A contour only where the density crosses s0; a field entirely above (the paper's: phi
    # >= 0.103 everywhere) or below it has none, and then no legend entry either.
    finite = image.phi[np.isfinite(image.phi)]
    if not (len(finite) and finite.min() < s0 < finite.max()):
        return []
    ax.contour(
        image.axis, image.axis, image.phi, levels=[s0], colors=CONTOUR, linewidths=1.2,
        linestyles="--",
    )  # fmt: skip
    return [Line2D([], [], color=CONTOUR, ls="--", label=f"threshold s0 = {s0:g}")]


__all__ = ["LABEL_LIMIT", "FieldImage", "configuration_figure", "field_image"]
