"""The final configuration of a run (Figs. 3, 4, 7, 8): the field, the sensors' threshold
contour, the robots' exact Voronoi cells, the sources, the robots, their paths, eternal links."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from masnet_mj.field import density
from masnet_mj.plots import style
from masnet_mj.plots.folders import RunData
from masnet_mj.voronoi import bounded_voronoi

#: Heat-map resolution (points per side).
GRID = 200


def field_grid(run: RunData, sources: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """phi on a GRID x GRID lattice of the arena; returns (axis [m], phi shape (GRID, GRID))."""
    scenario = run.scenario
    size = scenario.arena_size
    axis = (np.arange(GRID) + 0.5) * size / GRID
    xx, yy = np.meshgrid(axis, axis)
    s = len(sources)
    phi = density(
        np.column_stack([xx.ravel(), yy.ravel()]),
        sources,
        np.full(s, scenario.field.amplitude),
        np.full(s, scenario.field.decay),
    )
    return axis, phi.reshape(GRID, GRID)


def configuration_figure(run: RunData) -> Figure:
    """The arena at the last observed tick, with the robots' paths since the start."""
    fig, (ax,) = style.new_figure(style.SQUARE)
    traj = run.trajectories
    size = run.scenario.arena_size
    positions, sources = traj["positions"].astype(float), traj["sources"].astype(float)
    final, final_sources = positions[-1], sources[-1]
    axis, phi = field_grid(run, final_sources)
    image = ax.imshow(
        phi, origin="lower", extent=(0, size, 0, size), cmap="YlOrBr", interpolation="bilinear"
    )
    fig.colorbar(image, ax=ax, shrink=0.8, label="density φ(q)")
    ax.contour(
        axis,
        axis,
        phi,
        levels=[run.scenario.field.threshold],
        colors="tab:orange",
        linewidths=1.2,
        linestyles="--",
    )
    for cell in bounded_voronoi(final, size).cells:
        closed = np.vstack([cell, cell[:1]])
        ax.plot(closed[:, 0], closed[:, 1], color=style.CELL_COLOUR, lw=0.8)
    for i in range(positions.shape[1]):
        ax.plot(positions[:, i, 0], positions[:, i, 1], lw=0.7, alpha=0.6, color="tab:blue")
    for j in range(sources.shape[1]):
        ax.plot(sources[:, j, 0], sources[:, j, 1], lw=0.7, color=style.SOURCE_COLOUR, alpha=0.6)
    for a, b in traj["eternal_links"]:
        ax.plot(final[[a, b], 0], final[[a, b], 1], color=style.LINK_COLOUR, lw=1.0, alpha=0.8)
    ax.scatter(
        final_sources[:, 0],
        final_sources[:, 1],
        marker="*",
        s=160,
        color=style.SOURCE_COLOUR,
        edgecolor="k",
        zorder=5,
        label="sources",
    )
    ax.scatter(final[:, 0], final[:, 1], s=28, color=style.ROBOT_COLOUR, zorder=6, label="robots")
    for i, (x, y) in enumerate(final):
        ax.annotate(str(i), (x, y), xytext=(3, 3), textcoords="offset points", fontsize=7)
    _legend(ax, run.scenario.field.threshold, len(traj["eternal_links"]) > 0)
    ax.set_xlim(0, size)
    ax.set_ylim(0, size)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(f"Final configuration at t = {traj['t'][-1]:.1f} s: {run.label}")
    return fig


def _legend(ax: object, s0: float, links: bool) -> None:
    from matplotlib.lines import Line2D

    handles = [
        Line2D([], [], color="tab:orange", ls="--", label=f"threshold s0 = {s0:g}"),
        Line2D([], [], color=style.CELL_COLOUR, label="Voronoi cells"),
        Line2D([], [], color="tab:blue", alpha=0.6, label="robot paths"),
        Line2D([], [], marker="*", ls="", color=style.SOURCE_COLOUR, ms=10, label="sources"),
        Line2D([], [], marker="o", ls="", color=style.ROBOT_COLOUR, label="robots"),
    ]
    if links:
        handles.append(Line2D([], [], color=style.LINK_COLOUR, label="eternal links"))
    ax.legend(handles=handles, loc="upper left", fontsize=7, framealpha=0.85)  # type: ignore[attr-defined]


__all__ = ["configuration_figure", "field_grid"]
