"""Rerun recording of a run: the arena, the network and the metrics in one ``.rrd``.

The only package that talks to Rerun. :class:`Recorder` is the observer that logs a run
(:mod:`.recorder`); :func:`open_stream` opens the file or viewer it logs to and
:func:`blueprint` is the layout stored with it. The modules, one idea each:

    recorder   the observer: logging slots, what each frame logs, trails
    buffer     each frame's components buffered and sent in columns (send_columns)
    columns    the scalar series as columns (log10, workload spread)
    static     what is logged once: the run's geometry and the styling table
    styles     colours, the heat map's colour map, radii, draw orders
    arrow      line strips built straight from numpy as one Arrow array
    blueprint  the default layout
    stream     the recording stream and the scenario document
    readback   a recording read back (for videos)

The timelines and entity paths, what each entity holds and when it is logged:
``docs/recording.md``.
"""

from masnet_mj.naming import robot_name, source_name
from masnet_mj.recording.blueprint import blueprint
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
