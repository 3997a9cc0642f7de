"""What a recording logs once, static: the run's fixed geometry and every entity's styling.

The styling that never changes is logged once so that a frame sends only what moved: Rerun's
Python-side conversion of each component, not the bytes, is what a frame costs. A static
component hides temporal ones of the same name, so what changes during a run (the robots'
mode colours, the sensors' class ids) is never in these tables.
"""

from __future__ import annotations

import math
from enum import Enum, auto
from typing import TYPE_CHECKING, Any

import numpy as np
import rerun as rr

from masnet_mj.naming import robot_name, source_name
from masnet_mj.recording import styles as s

if TYPE_CHECKING:
    from masnet_mj.tick import RunInfo

#: Heat map resolution [pixels per side].
FIELD_PIXELS = 100


class PerRun(Enum):
    """A value of :data:`STYLES` that depends on the run, filled in by :func:`static_entities`."""

    ROBOT_NAMES = auto()
    ROBOT_COLORS = auto()
    HULL_RADIUS = auto()
    SOURCE_NAMES = auto()
    SOURCE_COLORS = auto()


#: Entity path -> (archetype, its static fields). Frames send the remaining fields.
STYLES: dict[str, tuple[Any, dict[str, Any]]] = {
    "arena/sources": (
        rr.Points2D,
        dict(
            labels=PerRun.SOURCE_NAMES,
            colors=PerRun.SOURCE_COLORS,
            radii=s.RADIUS_SOURCES,
            draw_order=s.Z_SOURCES,
        ),
    ),
    "arena/robots": (
        rr.Points2D,
        dict(labels=PerRun.ROBOT_NAMES, radii=PerRun.HULL_RADIUS, draw_order=s.Z_ROBOTS),
    ),
    "arena/centroids": (
        rr.Points2D,
        dict(radii=s.RADIUS_CENTROIDS, colors=PerRun.ROBOT_COLORS, draw_order=s.Z_MARKS),
    ),
    "arena/targets": (
        rr.Points2D,
        dict(radii=s.RADIUS_TARGETS, colors=[s.TARGET_COLOR], draw_order=s.Z_MARKS),
    ),
    "arena/target_segments": (
        rr.LineStrips2D,
        dict(radii=s.RADIUS_TARGET_SEGMENTS, draw_order=s.Z_SEGMENTS),
    ),
    "arena/trails": (
        rr.LineStrips2D,
        dict(radii=s.RADIUS_TRAILS, colors=PerRun.ROBOT_COLORS, draw_order=s.Z_TRAILS),
    ),
    "arena/cells": (
        rr.LineStrips2D,
        dict(radii=s.RADIUS_CELLS, colors=PerRun.ROBOT_COLORS, draw_order=s.Z_CELLS),
    ),
    "arena/links/eternal": (
        rr.LineStrips2D,
        dict(colors=[s.ETERNAL_LINK_COLOR], radii=s.RADIUS_ETERNAL_LINKS, draw_order=s.Z_LINKS),
    ),
    "arena/links/temporary": (
        rr.LineStrips2D,
        dict(colors=[s.TEMPORARY_LINK_COLOR], radii=s.RADIUS_TEMPORARY_LINKS, draw_order=s.Z_LINKS),
    ),
    "metrics/h1": (
        rr.SeriesLines,
        dict(names="H1 (information uncertainty)", colors=[s.H1_COLOR], widths=2.0),
    ),
    "metrics/h2": (
        rr.SeriesLines,
        dict(names="H2 (workload imbalance)", colors=[s.H2_COLOR], widths=2.0),
    ),
    "metrics/log10/h1": (
        rr.SeriesLines,
        dict(names="log10 H1", colors=[s.H1_COLOR], widths=2.0),
    ),
    "metrics/log10/h2": (
        rr.SeriesLines,
        dict(names="log10 H2", colors=[s.H2_COLOR], widths=2.0),
    ),
    "metrics/log10/workload_cv": (
        rr.SeriesLines,
        dict(names="log10 workload CV (std / mean)", colors=[s.SPREAD_COLOR], widths=2.0),
    ),
    "metrics/workload_cv": (
        rr.SeriesLines,
        dict(names="workload CV (std / mean)", colors=[s.SPREAD_COLOR], widths=2.0),
    ),
    "metrics/workload_summary": (
        rr.SeriesLines,
        dict(
            names=["min M_i", "mean M_i", "max M_i"],
            colors=s.SUMMARY_COLORS,
            widths=[1.5, 2.5, 1.5],
        ),
    ),
    "metrics/mean_centroid_distance": (
        rr.SeriesLines,
        dict(names="mean |p* - p| [m]", colors=[(60, 170, 90)], widths=2.0),
    ),
    "metrics/encroaching": (
        rr.SeriesLines,
        dict(names="robots encroaching", colors=[(250, 140, 20)], widths=2.0),
    ),
    "metrics/workloads": (
        rr.SeriesLines,
        dict(names=PerRun.ROBOT_NAMES, colors=PerRun.ROBOT_COLORS, widths=1.5),
    ),
}


#: Over a [network] that is not perfect (docs/network.md): each robot's believed centroid, in
#: its colour as its true one, hollow-looking (smaller), and the error from true to believed.
NETWORK_STYLES: dict[str, tuple[Any, dict[str, Any]]] = {
    "arena/believed_centroids": (
        rr.Points2D,
        dict(radii=s.RADIUS_CENTROIDS / 2, colors=PerRun.ROBOT_COLORS, draw_order=s.Z_MARKS),
    ),
    "arena/belief_errors": (
        rr.LineStrips2D,
        dict(
            radii=s.RADIUS_TARGET_SEGMENTS,
            colors=[s.BELIEF_ERROR_COLOR],
            draw_order=s.Z_SEGMENTS,
        ),
    ),
}


def _styles(info: RunInfo) -> dict[str, list[rr.AsComponents]]:
    """:data:`STYLES` (and :data:`NETWORK_STYLES` over a network) with the run's values."""
    names = [robot_name(i) for i in range(info.n_robots)]
    n_sources = len(info.scenario.sources.positions)
    values = {
        PerRun.ROBOT_NAMES: names,
        PerRun.ROBOT_COLORS: s.robot_colors(info.n_robots),
        PerRun.HULL_RADIUS: info.hull_radius,
        PerRun.SOURCE_NAMES: [source_name(j) for j in range(n_sources)],
        PerRun.SOURCE_COLORS: [s.SOURCE_COLOR] * n_sources,
    }
    styles = STYLES if info.scenario.network.perfect else STYLES | NETWORK_STYLES
    return {
        path: [
            archetype.from_fields(
                **{k: values[v] if isinstance(v, PerRun) else v for k, v in fields.items()}
            )
        ]
        for path, (archetype, fields) in styles.items()
    }


def _geometry(info: RunInfo, scenario_text: str) -> dict[str, list[rr.AsComponents]]:
    """The entities that only the run fixes: arena, sensors, eternal graph, scenario text."""
    size, n = info.arena_size, info.n_robots
    names = [robot_name(i) for i in range(n)]
    colors = s.robot_colors(n)
    square = np.array([[0, 0], [1, 0], [1, 1], [0, 1], [0, 0]], dtype=float) * size
    # Discrete cells: the sensors keep their positions; frames log only which robot each
    # reports to, as class ids that this context turns into the robot's colour and name.
    classes = [(i, names[i], tuple(int(c) for c in colors[i])) for i in range(n)]
    return {
        # Rotating the plane by pi about x maps (x, y) to (x, size - y) after the translation:
        # y up in the viewer, with arena coordinates kept in the data.
        "arena": [
            rr.Transform3D(
                translation=[0.0, size, 0.0],
                rotation=rr.RotationAxisAngle(axis=[1.0, 0.0, 0.0], radians=math.pi),
            )
        ],
        "arena/boundary": [
            rr.LineStrips2D(
                [square],
                colors=[s.BOUNDARY_COLOR],
                radii=s.RADIUS_BOUNDARY,
                draw_order=s.Z_LINKS,
            )
        ],
        # One image pixel is one arena cell of the heat map.
        "arena/field": [rr.Transform3D(scale=[size / FIELD_PIXELS, size / FIELD_PIXELS, 1.0])],
        "arena/sensors": [
            rr.AnnotationContext(classes),
            rr.Points2D(info.sensors, radii=s.RADIUS_SENSORS, draw_order=s.Z_SENSORS),
        ],
        "network/eternal": [
            rr.GraphNodes(names, labels=names, colors=colors),
            rr.GraphEdges(
                [(names[i], names[j]) for i, j in info.eternal_links], graph_type="undirected"
            ),
        ],
        "scenario": [rr.TextDocument(scenario_text, media_type=rr.MediaType.TEXT)],
    }


def static_entities(info: RunInfo, scenario_text: str) -> dict[str, list[rr.AsComponents]]:
    """Everything logged once, static: entity path -> archetypes to log there.

    Args:
        info: The run.
        scenario_text: The scenario document (see :func:`.stream.scenario_document`).
    """
    return _geometry(info, scenario_text) | _styles(info)


def log_static(rec: rr.RecordingStream, info: RunInfo, scenario_text: str) -> None:
    """Log :func:`static_entities` to rec."""
    for path, archetypes in static_entities(info, scenario_text).items():
        rec.log(path, *archetypes, static=True)
