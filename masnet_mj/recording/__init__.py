"""Rerun recording of a run: the arena, the network and the metrics in one ``.rrd``.

The only package that talks to Rerun. :class:`Recorder` is the observer that logs a run
(:mod:`.recorder`); :func:`open_stream` opens the file or viewer it logs to and
:func:`blueprint` is the layout stored with it. The modules, one idea each:

    recorder   the observer: logging slots, per-frame logging, trails, buffered series
    static     what is logged once: the run's geometry and the styling table
    styles     colours, the heat map's colour map, radii, draw orders
    arrow      per-frame component batches built straight from numpy
    blueprint  the default layout
    stream     the recording stream and the scenario document
    labels     robot and source labels

Timelines: ``sim_time`` (a duration, tick / control rate) and ``tick`` (the control tick).

Entity paths (arena entities in arena coordinates [m]; a static transform at ``arena`` turns
the viewer's y-down 2D space so that y points up, as in the paper's figures). Styling that never
changes (radii, fixed colours, draw order) is logged once, static; frames carry only what moves:

    arena                   static  the y-up transform
    arena/boundary          static  LineStrips2D: the square (0, arena_size)^2
    arena/field                     Image: heat map of phi, re-logged when a source has moved;
                                    grey where phi < s0 (a sensor there reads 0)
    arena/sensors           static  Points2D positions; class_ids = the robot each sensor
                                    reports to (the discrete Voronoi cells), re-logged when
                                    a sensor changes robot
    arena/sources                   Points2D, labelled source_00, ...
    arena/robots                    Points2D with the hull radius, labelled robot_00, ...,
                                    coloured by mode (CVT blue, encroach orange); the
                                    colours re-logged only when a mode changes
    arena/trails                    LineStrips2D: each robot's path so far, a vertex every
                                    TRAIL_STEP travelled, re-logged when a trail grows
    arena/centroids                 Points2D: p_i*
    arena/targets                   Points2D: the policy's targets
    arena/target_segments           LineStrips2D: robot -> target
    arena/cells                     LineStrips2D: exact Voronoi cells clipped to the arena
    arena/links/eternal             LineStrips2D: eternal links (thick, solid)
    arena/links/temporary           LineStrips2D: Voronoi-neighbour links (thin)
    network/eternal         static  GraphNodes + GraphEdges: the eternal links' graph
    scenario                static  TextDocument: the scenario file (and any overrides)
    metrics/h1, metrics/h2, metrics/mean_centroid_distance, metrics/encroaching
                                    Scalars, sent in columns
    metrics/workloads               Scalars, one series per robot, sent in columns
    camera/top_down                 EncodedImage (JPEG) when frames are given (``--render``)
"""

from masnet_mj.recording.blueprint import blueprint
from masnet_mj.recording.labels import robot_name, source_name
from masnet_mj.recording.recorder import DEFAULT_HZ, SERIES_FLUSH_ROWS, TRAIL_STEP, Recorder
from masnet_mj.recording.static import FIELD_PIXELS
from masnet_mj.recording.stream import APPLICATION_ID, open_stream, scenario_document
from masnet_mj.recording.styles import (
    BELOW_THRESHOLD_COLOR,
    MODE_COLORS,
    heat_colors,
    robot_colors,
)

__all__ = [
    "APPLICATION_ID",
    "BELOW_THRESHOLD_COLOR",
    "DEFAULT_HZ",
    "FIELD_PIXELS",
    "MODE_COLORS",
    "SERIES_FLUSH_ROWS",
    "TRAIL_STEP",
    "Recorder",
    "blueprint",
    "heat_colors",
    "open_stream",
    "robot_colors",
    "robot_name",
    "scenario_document",
    "source_name",
]
