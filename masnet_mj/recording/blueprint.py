"""The default layout stored with a recording."""

from __future__ import annotations

import rerun.blueprint as rrb

from masnet_mj.scenario import ARENA_SIZE

# Margin around the arena in the arena view, as a fraction of its side.
_MARGIN = 0.02


def blueprint(
    *, camera: bool = False, follow: bool = False, arena_size: float = ARENA_SIZE
) -> rrb.Blueprint:
    """The default layout: the arena large on the left; H1, H2 and the workloads beside it.

    Args:
        camera: Add a tab with the MuJoCo top-down frames.
        follow: Start with the time cursor on the newest data (e.g. the end of a saved run)
            instead of the viewer's default.
        arena_size: Side of the arena [m] (``RunInfo.arena_size``), framed by the arena view.
    """
    bounds = [-_MARGIN * arena_size, (1.0 + _MARGIN) * arena_size]
    arena = rrb.Spatial2DView(
        name="arena",
        origin="/",
        contents=["+ /arena/**"],
        visual_bounds=rrb.VisualBounds2D(x_range=bounds, y_range=bounds),
    )
    extra: list[rrb.View] = [
        rrb.TimeSeriesView(
            name="mean distance to centroid",
            origin="/metrics/mean_centroid_distance",
        ),
        rrb.TimeSeriesView(name="robots encroaching", origin="/metrics/encroaching"),
        rrb.GraphView(name="eternal links", origin="/network"),
        rrb.TextDocumentView(name="scenario", origin="/scenario"),
    ]
    if camera:
        extra.insert(0, rrb.Spatial2DView(name="MuJoCo top-down", origin="/camera"))
    return rrb.Blueprint(
        rrb.Horizontal(
            arena,
            rrb.Vertical(
                rrb.TimeSeriesView(name="H1", origin="/metrics/h1"),
                rrb.TimeSeriesView(name="H2", origin="/metrics/h2"),
                rrb.TimeSeriesView(name="workloads", origin="/metrics/workloads"),
                rrb.Tabs(*extra),
            ),
            column_shares=[3, 2],
        ),
        rrb.TimePanel(timeline="sim_time", play_state="following" if follow else None),
        collapse_panels=True,
    )
