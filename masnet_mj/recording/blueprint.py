"""The default layout stored with a recording: what a new user sees first.

The arena view shows the robots, the sources, the current cells, the centroids and the field;
the layers that blur it at a glance (sensor dots, trails, links, targets) are in the view but
hidden, one click away in the blueprint panel, and all shown in a second arena view in the
tabs. Beside it: log10 H1 and log10 H2 with the workloads' spread (Rerun's plots have no log
axis) and the workloads' min / mean / max; below them, in tabs, the MuJoCo frames (first, when
recorded), each robot's workload, the raw series, the eternal graph and the scenario.

Rerun's 2D views put y down and cannot be flipped (``VisualBounds2D`` with a reversed range
does not mirror the view), so a static transform at ``arena`` turns the data over: the arena
reads y up, while the hover readout of the arena view shows the view's own coordinate,
``size - y`` (the selection panel shows the logged positions, in arena coordinates).
"""

from __future__ import annotations

import inspect
from typing import Any

import rerun.blueprint as rrb

from masnet_mj.scenario import ARENA_SIZE

# Margin around the arena in the arena view, as a fraction of its side.
_MARGIN = 0.02

#: Entities of the arena view that are hidden by default (shown in the "all layers" view).
HIDDEN_LAYERS = (
    "/arena/sensors",
    "/arena/trails",
    "/arena/links/eternal",
    "/arena/links/temporary",
    "/arena/targets",
    "/arena/target_segments",
)


def _arena_views(arena_size: float) -> tuple[rrb.Spatial2DView, rrb.Spatial2DView]:
    """The at-a-glance arena view and the one with every layer."""
    bounds = [-_MARGIN * arena_size, (1.0 + _MARGIN) * arena_size]
    visual_bounds = rrb.VisualBounds2D(x_range=bounds, y_range=bounds)
    hidden = rrb.EntityBehavior(visible=False)
    glance = rrb.Spatial2DView(
        name="arena",
        origin="/",
        contents=["+ /arena/**"],
        visual_bounds=visual_bounds,
        overrides={path: hidden for path in HIDDEN_LAYERS},
    )
    every_layer = rrb.Spatial2DView(
        name="arena, all layers",
        origin="/",
        contents=["+ /arena/**"],
        visual_bounds=visual_bounds,
    )
    return glance, every_layer


def _series(name: str, origin: str, *, legend: bool = True) -> rrb.TimeSeriesView:
    return rrb.TimeSeriesView(
        name=name,
        origin=origin,
        plot_legend=rrb.PlotLegend(corner="RightTop", visible=legend),
    )


def blueprint(
    *, camera: bool = False, follow: bool = False, arena_size: float = ARENA_SIZE
) -> rrb.Blueprint:
    """The default layout: the arena large on the left; the log-scale metrics beside it.

    Args:
        camera: Add the MuJoCo top-down frames, as the tab shown first below the plots.
        follow: Start with the time cursor on the newest data (e.g. the end of a saved run)
            instead of the viewer's default, where the installed rerun-sdk's blueprint can
            hold a play state (0.41-0.44; from 0.45 the viewer follows a live stream itself).
        arena_size: Side of the arena [m] (``RunInfo.arena_size``), framed by the arena views.
    """
    glance, every_layer = _arena_views(arena_size)
    tabs: list[rrb.View] = [
        # Twelve legend entries would cover the curves: the colours are the robots' (as their
        # cells and centroids in the arena), a hover names the series.
        _series("workloads per robot", "/metrics/workloads", legend=False),
        every_layer,
        _series("H1 (linear)", "/metrics/h1"),
        _series("H2 (linear)", "/metrics/h2"),
        _series("workload CV (linear)", "/metrics/workload_cv"),
        _series("mean distance to centroid", "/metrics/mean_centroid_distance"),
        _series("robots encroaching", "/metrics/encroaching"),
        rrb.GraphView(name="eternal links", origin="/network"),
        rrb.TextDocumentView(name="scenario", origin="/scenario"),
        rrb.TextLogView(name="events", origin="/events"),
    ]
    if camera:
        tabs.insert(0, rrb.Spatial2DView(name="MuJoCo top-down", origin="/camera"))
    plots = rrb.Vertical(
        _series("log10 H1, log10 H2, log10 workload CV", "/metrics/log10"),
        _series("workloads: min / mean / max", "/metrics/workload_summary"),
        # The camera's frames are square: the tabs get the room to show them large.
        rrb.Tabs(*tabs, active_tab=0),
        row_shares=[2, 2, 4 if camera else 3],
    )
    return rrb.Blueprint(
        rrb.Horizontal(glance, plots, column_shares=[3, 2]),
        _time_panel(follow),
        collapse_panels=True,
    )


def _time_panel(follow: bool) -> rrb.TimePanel:
    """The time panel on ``sim_time``, collapsed to its play bar (the streams list would take a
    third of the window), following the newest data if asked and if this rerun-sdk can say so.
    """
    options: dict[str, Any] = {"timeline": "sim_time", "state": "collapsed"}
    # rerun-sdk 0.41-0.44 store the play state in the blueprint; 0.45 removed the keyword (the
    # viewer keeps it itself, and follows a live stream, --spawn or a pipe, by default). Asked
    # of the signature rather than of a version number, so a release that brings it back works.
    if follow and "play_state" in inspect.signature(rrb.TimePanel).parameters:
        options["play_state"] = "following"
    return rrb.TimePanel(**options)


__all__ = ["HIDDEN_LAYERS", "blueprint"]
