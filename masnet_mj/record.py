"""Rerun recording of a run: the arena, the network and the metrics in one ``.rrd``.

The only module that talks to Rerun. A :class:`Recorder` is an observer of
:meth:`masnet_mj.simulation.Simulation.run`: it receives every control tick's state and logs
one frame at the logging rate (``hz`` of simulated time, 20 by default), independent of the
control rate. It only reads the state, so a recorded run is the same run as an unrecorded one.

Timelines: ``sim_time`` (a duration, tick / control rate) and ``tick`` (the control tick).

Entity paths (arena entities in arena coordinates [m]; a static transform at ``arena`` turns
the viewer's y-down 2D space so that y points up, as in the paper's figures). Styling that never
changes (radii, fixed colours, draw order) is logged once, static; frames carry only what moves:

    arena                   static  the y-up transform
    arena/boundary          static  LineStrips2D: the square (0, 1)^2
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

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pyarrow as pa
import rerun as rr
import rerun.blueprint as rrb

from masnet_mj.exceptions import OutputError
from masnet_mj.naming import robot_name, source_name
from masnet_mj.scenario import ARENA_SIZE

if TYPE_CHECKING:
    from masnet_mj.tick import FieldSnapshot, RunInfo, TickState

APPLICATION_ID = "masnet-mj"
#: Default logging rate [Hz of simulated time].
DEFAULT_HZ = 20.0
#: Heat map resolution [pixels per side].
FIELD_PIXELS = 100
#: A source that moved this far [m] since the last heat map makes a new one (a pixel).
FIELD_RELOG_DISTANCE = ARENA_SIZE / FIELD_PIXELS
#: A trail gains a vertex once its robot is this far [m] from the previous vertex (half a
#: hull radius), so a trail grows with the distance travelled, not with the run's length.
TRAIL_STEP = 0.01
#: Scalar rows are buffered and sent with send_columns once this many have gathered.
SERIES_FLUSH_ROWS = 40
# The scalar series, in the order of a buffered row's fields after (tick, time).
_SERIES = (
    "metrics/h1",
    "metrics/h2",
    "metrics/mean_centroid_distance",
    "metrics/encroaching",
    "metrics/workloads",
)

MODE_COLORS = np.array([[60, 120, 230], [250, 140, 20]], dtype=np.uint8)  # CVT, encroach
BELOW_THRESHOLD_COLOR = np.array([96, 96, 96], dtype=np.uint8)
# Viridis at five stops; the heat map interpolates between them.
_VIRIDIS = np.array(
    [[68, 1, 84], [59, 82, 139], [33, 145, 140], [94, 201, 98], [253, 231, 37]], dtype=float
)
# Twelve distinct hues (one per robot in the paper's set-up), repeated for larger teams.
_PALETTE = np.array(
    [
        [31, 119, 180],
        [255, 127, 14],
        [44, 160, 44],
        [214, 39, 40],
        [148, 103, 189],
        [140, 86, 75],
        [227, 119, 194],
        [127, 127, 127],
        [188, 189, 34],
        [23, 190, 207],
        [174, 199, 232],
        [255, 187, 120],
    ],
    dtype=np.uint8,
)

# Draw order, back to front.
_Z_FIELD, _Z_SENSORS, _Z_CELLS, _Z_LINKS, _Z_TRAILS = -30.0, -20.0, -10.0, -5.0, 0.0
_Z_SEGMENTS, _Z_MARKS, _Z_ROBOTS, _Z_SOURCES = 5.0, 10.0, 20.0, 30.0


def robot_colors(n: int) -> np.ndarray:
    """One colour per robot, the same in every view. Shape (n, 3) uint8."""
    return _PALETTE[np.arange(n) % len(_PALETTE)]


def _viridis_lut(levels: int) -> np.ndarray:
    """Viridis, interpolated linearly between its stops, at evenly spaced levels. (levels, 3)."""
    u = np.linspace(0.0, len(_VIRIDIS) - 1, levels)
    lo = np.minimum(u.astype(int), len(_VIRIDIS) - 2)
    frac = (u - lo)[:, None]
    return (_VIRIDIS[lo] * (1.0 - frac) + _VIRIDIS[lo + 1] * frac).round().astype(np.uint8)


# 256 levels: finer than the 8-bit colour channels, so the heat map shows no banding.
_HEAT_LUT = _viridis_lut(256)


def heat_colors(values: np.ndarray, s0: float, vmax: float) -> np.ndarray:
    """Colour-map densities: viridis over [s0, vmax], grey below the threshold s0.

    Args:
        values: Densities phi. Any shape (...).
        s0: Detection threshold [density].
        vmax: Density mapped to the top of the colour map [density].

    Returns:
        RGB colours. Shape (..., 3) uint8.
    """
    span = max(vmax - s0, 1e-12)
    top = len(_HEAT_LUT) - 1
    level = np.clip((values - s0) * (top / span) + 0.5, 0.0, top).astype(np.intp)
    rgb = _HEAT_LUT[level]
    rgb[values < s0] = BELOW_THRESHOLD_COLOR
    return rgb


# The Arrow type of a batch of 2D line strips, taken from Rerun itself.
_STRIPS_TYPE = rr.components.LineStrip2DBatch([[[0.0, 0.0], [1.0, 1.0]]]).as_arrow_array().type


def _strips(points: np.ndarray, lengths: np.ndarray) -> pa.Array:
    """Line strips of varying length as one Arrow array, built without a loop per strip.

    Args:
        points: All strips' vertices, one strip after the other. Shape (sum(lengths), 2) [m].
        lengths: Vertex count of each strip. Shape (k,) int.
    """
    flat = pa.array(np.ascontiguousarray(points, dtype=np.float32).ravel())
    offsets = np.zeros(len(lengths) + 1, dtype=np.int32)
    np.cumsum(lengths, out=offsets[1:])
    vertices = pa.FixedSizeListArray.from_arrays(flat, type=_STRIPS_TYPE.value_type)
    return pa.ListArray.from_arrays(pa.array(offsets), vertices, type=_STRIPS_TYPE)


def _segments(a: np.ndarray, b: np.ndarray) -> pa.Array:
    """Two-point strips from a[k] to b[k], as line strips (see :func:`_strips`).

    Args:
        a: Start points. Shape (k, 2) [m].
        b: End points. Shape (k, 2) [m].
    """
    return _strips(np.stack([a, b], axis=1).reshape(-1, 2), np.full(len(a), 2))


# Per-frame data is logged as bare component batches: building an archetype (from_fields
# walks every field) costs more in Python than the conversion itself, on every log call.
_POSITIONS = rr.Points2D.descriptor_positions()
_STRIPS = rr.LineStrips2D.descriptor_strips()


def _points(positions: np.ndarray) -> list[rr.DescribedComponentBatch]:
    """The positions component of Points2D. positions: Shape (k, 2) [m]."""
    return [rr.components.Position2DBatch(positions).described(_POSITIONS)]


def _line_strips(strips: pa.Array) -> list[rr.DescribedComponentBatch]:
    """The strips component of LineStrips2D, from :func:`_strips` or :func:`_segments`."""
    return [rr.components.LineStrip2DBatch(strips).described(_STRIPS)]


class Recorder:
    """Logs a run to a Rerun recording stream; pass it to ``Simulation.run(observers=[...])``.

    The static data (arena, sensors, eternal graph, scenario, blueprint-ready styling) is
    logged on construction. Call :meth:`close` after the run, also after an interrupted one:
    it sends the buffered series and flushes, which leaves a complete recording.

    Args:
        info: The static description of the run to be recorded (``Simulation.info``).
        stream: Where to log; see :func:`open_stream`.
        hz: Logging rate [Hz of simulated time]; every tick is logged if it is at least the
            control rate.
        scenario_text: The scenario document to store (defaults to the scenario file's text).
        frames: Called at each logged tick for a camera image, shape (h, w, 3) uint8.
    """

    def __init__(
        self,
        info: RunInfo,
        stream: rr.RecordingStream,
        *,
        hz: float = DEFAULT_HZ,
        scenario_text: str | None = None,
        frames: Callable[[], np.ndarray] | None = None,
    ) -> None:
        if not hz > 0 or not math.isfinite(hz):
            raise ValueError(f"logging rate must be a positive number, got {hz}")
        self.rec = stream
        self.info = info
        scenario = info.scenario
        self.n = info.n_robots
        self.hz = hz
        self.rate = scenario.control.rate
        self.frames = frames
        self.threshold = scenario.field.threshold
        self.names = [robot_name(i) for i in range(self.n)]
        self.colors = robot_colors(self.n)
        side = (np.arange(FIELD_PIXELS) + 0.5) * (ARENA_SIZE / FIELD_PIXELS)
        gx, gy = np.meshgrid(side, side)  # row r is y = side[r]: image row 0 is y ~ 0
        self._pixels = np.column_stack([gx.ravel(), gy.ravel()])
        self._field_vmax: float | None = None
        self._field_sources: np.ndarray | None = None
        self._last_slot = -1
        self._modes = np.zeros(self.n, dtype=int)
        self._modes_logged: np.ndarray | None = None
        self._trail = np.zeros((self.n, 256, 2))
        self._trail_len = np.zeros(self.n, dtype=int)
        self._trail_logged: np.ndarray | None = None
        self._assignment_logged: np.ndarray | None = None
        self._assignment_seen: np.ndarray | None = None
        self._rows: list[tuple[int, float, float, float, float, int, np.ndarray]] = []
        self._series_sent = dict.fromkeys(_SERIES, 0)
        self._log_static(scenario_text)

    # ----------------------------------------------------------------------------------------
    # Static data.

    def _log_static(self, scenario_text: str | None) -> None:
        rec, info, n = self.rec, self.info, self.n
        scenario = info.scenario
        # Rotating the plane by pi about x maps (x, y) to (x, 1 - y) after the translation: y up
        # in the viewer, with arena coordinates kept in the data.
        rec.log(
            "arena",
            rr.Transform3D(
                translation=[0.0, ARENA_SIZE, 0.0],
                rotation=rr.RotationAxisAngle(axis=[1.0, 0.0, 0.0], radians=math.pi),
            ),
            static=True,
        )
        square = np.array([[0, 0], [1, 0], [1, 1], [0, 1], [0, 0]], dtype=float) * ARENA_SIZE
        rec.log(
            "arena/boundary",
            rr.LineStrips2D([square], colors=[[230, 230, 230]], radii=0.003, draw_order=_Z_LINKS),
            static=True,
        )
        rec.log(
            "arena/field",
            rr.Transform3D(scale=[ARENA_SIZE / FIELD_PIXELS, ARENA_SIZE / FIELD_PIXELS, 1.0]),
            static=True,
        )
        # Discrete cells: the sensors keep their positions; frames log only which robot each
        # reports to, as class ids that this context turns into the robot's colour and name.
        rec.log(
            "arena/sensors",
            rr.AnnotationContext(
                [(i, self.names[i], tuple(int(c) for c in self.colors[i])) for i in range(n)]
            ),
            static=True,
        )
        rec.log(
            "arena/sensors",
            rr.Points2D(info.sensors, radii=0.0022, draw_order=_Z_SENSORS),
            static=True,
        )
        source_names = [source_name(j) for j in range(len(scenario.sources.positions))]
        # The styling that never changes is logged once here, so that a frame sends only what
        # moved: Rerun's Python-side conversion of each component, not the bytes, is what a
        # frame costs. (A static component hides temporal ones of the same name, so the mode
        # colours, which change, are never static.)
        rec.log(
            "arena/sources",
            rr.Points2D.from_fields(
                labels=source_names,
                colors=[[230, 40, 30]] * len(source_names),
                radii=0.012,
                draw_order=_Z_SOURCES,
            ),
            static=True,
        )
        rec.log(
            "arena/robots",
            rr.Points2D.from_fields(
                labels=self.names, radii=info.hull_radius, draw_order=_Z_ROBOTS
            ),
            static=True,
        )
        rec.log(
            "arena/centroids",
            rr.Points2D.from_fields(radii=0.006, colors=self.colors, draw_order=_Z_MARKS),
            static=True,
        )
        rec.log(
            "arena/targets",
            rr.Points2D.from_fields(radii=0.004, colors=[[255, 255, 255]], draw_order=_Z_MARKS),
            static=True,
        )
        rec.log(
            "arena/target_segments",
            rr.LineStrips2D.from_fields(radii=0.0015, draw_order=_Z_SEGMENTS),
            static=True,
        )
        rec.log(
            "arena/trails",
            rr.LineStrips2D.from_fields(radii=0.0015, colors=self.colors, draw_order=_Z_TRAILS),
            static=True,
        )
        rec.log(
            "arena/cells",
            rr.LineStrips2D.from_fields(radii=0.0018, colors=self.colors, draw_order=_Z_CELLS),
            static=True,
        )
        rec.log(
            "arena/links/eternal",
            rr.LineStrips2D.from_fields(
                colors=[[240, 240, 240]], radii=0.0035, draw_order=_Z_LINKS
            ),
            static=True,
        )
        rec.log(
            "arena/links/temporary",
            rr.LineStrips2D.from_fields(colors=[[255, 215, 0]], radii=0.0012, draw_order=_Z_LINKS),
            static=True,
        )
        edges = [(self.names[i], self.names[j]) for i, j in info.eternal_links]
        rec.log(
            "network/eternal",
            rr.GraphNodes(self.names, labels=self.names, colors=self.colors),
            rr.GraphEdges(edges, graph_type="undirected"),
            static=True,
        )
        if scenario_text is None:
            scenario_text = scenario_document(scenario.path)
        rec.log(
            "scenario", rr.TextDocument(scenario_text, media_type=rr.MediaType.TEXT), static=True
        )
        self._log_series_styles()

    def _log_series_styles(self) -> None:
        rec = self.rec
        styles = {
            "metrics/h1": ("H1 (information uncertainty)", [60, 120, 230]),
            "metrics/h2": ("H2 (workload imbalance)", [230, 80, 60]),
            "metrics/mean_centroid_distance": ("mean |p* - p| [m]", [60, 170, 90]),
            "metrics/encroaching": ("robots encroaching", [250, 140, 20]),
        }
        for path, (name, color) in styles.items():
            rec.log(path, rr.SeriesLines(names=name, colors=[color], widths=2.0), static=True)
        rec.log(
            "metrics/workloads",
            rr.SeriesLines(names=self.names, colors=self.colors, widths=1.5),
            static=True,
        )

    # ----------------------------------------------------------------------------------------
    # Per tick.

    def __call__(self, state: TickState) -> None:
        """Observe one control tick; log it if a logging slot has started (or it is the last)."""
        self._modes = state.targets.modes
        self._extend_trails(state.positions)
        # Logging slot of this tick; the epsilon absorbs rounding of tick * hz / rate.
        slot = math.floor(state.tick * self.hz / self.rate + 1e-9)
        if slot <= self._last_slot and not state.final:
            return
        self._last_slot = slot
        self.log_tick(state)

    def log_tick(self, state: TickState) -> None:
        """Log one frame of the arena and buffer one row of the series."""
        rec = self.rec
        rec.set_time("tick", sequence=state.tick)
        rec.set_time("sim_time", duration=state.time)
        positions = state.positions
        if state.field is not None:
            self.log_field(state.field)
        self.log_robots(positions)
        rec.log("arena/sources", _points(state.sources))
        self.log_discrete_cells(state.partition.assignment)
        rec.log("arena/centroids", _points(state.partition.centroids))
        targets = state.targets.positions
        rec.log("arena/targets", _points(targets))
        rec.log("arena/target_segments", _line_strips(_segments(positions, targets)))
        self.log_cells(state.cells)
        self.log_links(positions, state.temporary_links)
        if self.frames is not None:
            rec.log("camera/top_down", rr.Image(self.frames()).compress(jpeg_quality=85))
        encroaching = state.encroaching
        # One tuple, appended in one step: a Ctrl-C between two statements never leaves the
        # series columns of unequal length.
        self._rows.append(
            (
                state.tick,
                state.time,
                state.h1,
                state.h2,
                state.mean_centroid_distance,
                encroaching,
                state.partition.masses.copy(),
            )
        )
        if len(self._rows) >= SERIES_FLUSH_ROWS:
            self.flush_series()

    def log_field(self, field: FieldSnapshot) -> None:
        """Re-log the heat map if a source moved by a pixel since the last one."""
        sources = field.sources
        moved = self._field_sources is None or bool(
            np.max(np.linalg.norm(sources - self._field_sources, axis=1)) >= FIELD_RELOG_DISTANCE
        )
        if not moved:
            return
        self._field_sources = sources.copy()
        phi = field.sample(self._pixels)
        if self._field_vmax is None:
            # A fixed scale for the whole run, so colours compare across time.
            self._field_vmax = float(phi.max())
        image = heat_colors(phi, self.threshold, self._field_vmax)
        self.rec.log(
            "arena/field",
            rr.Image(image.reshape(FIELD_PIXELS, FIELD_PIXELS, 3), draw_order=_Z_FIELD),
        )

    def log_robots(self, positions: np.ndarray) -> None:
        """Robots coloured by mode (the colours only when a mode changed), and their trails."""
        rec = self.rec
        rec.log("arena/robots", _points(positions))
        if self._modes_logged is None or not np.array_equal(self._modes, self._modes_logged):
            self._modes_logged = self._modes.copy()
            colors = MODE_COLORS[self._modes]
            rec.log("arena/robots", rr.Points2D.from_fields(colors=colors))
            rec.log("arena/target_segments", rr.LineStrips2D.from_fields(colors=colors))
        # Trails change only when one gains a vertex. Their ends lag the robots by less than
        # TRAIL_STEP, which is under the hull radius: the gap is hidden beneath the robot.
        if self._trail_logged is not None and np.array_equal(self._trail_len, self._trail_logged):
            return
        self._trail_logged = self._trail_len.copy()
        keep = np.arange(self._trail.shape[1])[None, :] < self._trail_len[:, None]
        rec.log(
            "arena/trails",
            _line_strips(_strips(self._trail[keep], self._trail_len)),
        )

    def log_discrete_cells(self, assignment: np.ndarray) -> None:
        """Each sensor's robot, as class ids; re-logged only when a sensor changed robot.

        Args:
            assignment: Robot index per sensor. Shape (m,) int.
        """
        # The partition tracker hands out the same read-only array until a sensor changes
        # cell: the identity test skips the comparison on most frames.
        if assignment is self._assignment_seen:
            return
        self._assignment_seen = assignment
        if self._assignment_logged is not None and np.array_equal(
            assignment, self._assignment_logged
        ):
            return
        self._assignment_logged = assignment.copy()
        self.rec.log(
            "arena/sensors", rr.Points2D.from_fields(class_ids=assignment.astype(np.uint16))
        )

    def log_cells(self, cells: list[np.ndarray] | None) -> None:
        """Exact Voronoi cells clipped to the arena (None: no diagram, robots coincide).

        Args:
            cells: Each shape (k, 2) [m].
        """
        if cells is None:
            return
        closed = np.concatenate([np.concatenate([cell, cell[:1]]) for cell in cells])
        lengths = np.array([len(cell) + 1 for cell in cells])
        self.rec.log("arena/cells", _line_strips(_strips(closed, lengths)))

    def log_links(self, positions: np.ndarray, temporary: np.ndarray) -> None:
        """Eternal and temporary links between the robots' current positions."""
        eternal = self.info.eternal_links
        if not len(eternal) and not len(temporary):
            return
        self.rec.log(
            "arena/links/eternal",
            _line_strips(_segments(positions[eternal[:, 0]], positions[eternal[:, 1]])),
        )
        temporary = np.asarray(temporary, dtype=np.intp).reshape(-1, 2)
        self.rec.log(
            "arena/links/temporary",
            _line_strips(_segments(positions[temporary[:, 0]], positions[temporary[:, 1]])),
        )

    def _extend_trails(self, positions: np.ndarray) -> None:
        last = self._trail[np.arange(self.n), np.maximum(self._trail_len - 1, 0)]
        grow = (self._trail_len == 0) | (np.linalg.norm(positions - last, axis=1) >= TRAIL_STEP)
        if not np.any(grow):
            return
        if self._trail_len.max() + 1 > self._trail.shape[1]:
            self._trail = np.concatenate([self._trail, np.zeros_like(self._trail)], axis=1)
        idx = np.flatnonzero(grow)
        self._trail[idx, self._trail_len[idx]] = positions[idx]
        self._trail_len[idx] += 1

    # ----------------------------------------------------------------------------------------
    # Series and closing.

    def flush_series(self) -> None:
        """Send the buffered scalar rows in columns (one send_columns call per series).

        Each series remembers how many rows it has sent, so a Ctrl-C between two calls leaves
        the others to be sent by the next flush (at close) without sending any row twice.
        """
        for column, path in enumerate(_SERIES, start=2):
            rows = self._rows[self._series_sent[path] :]
            if not rows:
                continue
            ticks = np.array([row[0] for row in rows], dtype=np.int64)
            times = np.array([row[1] for row in rows], dtype=float)
            values = np.array([row[column] for row in rows], dtype=float)
            self.rec.send_columns(
                path,
                indexes=[
                    rr.TimeColumn("tick", sequence=ticks),
                    rr.TimeColumn("sim_time", duration=times),
                ],
                columns=rr.Scalars.columns(scalars=values),
            )
            self._series_sent[path] += len(rows)
        sent = min(self._series_sent.values())
        if sent:
            del self._rows[:sent]
            for path in _SERIES:
                self._series_sent[path] -= sent

    def close(self) -> str | None:
        """Send what is buffered and flush the stream; the recording is then complete.

        Returns:
            None, or in one line why the recording could not be delivered (a viewer that
            could not be reached, a full disk). It never raises, so that the run's own files
            are still written.
        """
        try:
            self.flush_series()
            self.rec.flush()
        except (RuntimeError, OSError) as exc:
            return f"recording not completed: {str(exc).splitlines()[0] if str(exc) else exc}"
        finally:
            self.rec.disconnect()
        return None


# --------------------------------------------------------------------------------------------
# Streams and layout.


def blueprint(*, camera: bool = False, follow: bool = False) -> rrb.Blueprint:
    """The default layout: the arena large on the left; H1, H2 and the workloads beside it.

    Args:
        camera: Add a tab with the MuJoCo top-down frames.
        follow: Start with the time cursor on the newest data (e.g. the end of a saved run)
            instead of the viewer's default.
    """
    arena = rrb.Spatial2DView(
        name="arena",
        origin="/",
        contents=["+ /arena/**"],
        visual_bounds=rrb.VisualBounds2D(x_range=[-0.02, 1.02], y_range=[-0.02, 1.02]),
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


def open_stream(
    *,
    rrd: Path | None = None,
    spawn: bool = False,
    name: str = "",
    layout: rrb.Blueprint | None = None,
) -> rr.RecordingStream:
    """A recording stream to a file, a live viewer, or both.

    Args:
        rrd: Save the recording to this file (its folder is created).
        spawn: Start a viewer and stream to it.
        name: The recording's name, shown by the viewer.
        layout: The default blueprint stored with the recording.

    Raises:
        OutputError: If the file cannot be opened.
    """
    rec = rr.RecordingStream(APPLICATION_ID)
    # Only the two simulation timelines: wall-clock log time would differ between identical runs.
    rec.set_log_time_enabled(False)
    rec.set_log_tick_enabled(False)
    sinks: list[rr.FileSink | rr.GrpcSink] = []
    if spawn:
        rec.spawn(connect=False)
        sinks.append(rr.GrpcSink())
    if rrd is not None:
        try:
            rrd.parent.mkdir(parents=True, exist_ok=True)
            sinks.append(rr.FileSink(str(rrd)))
        except (OSError, ValueError) as exc:
            raise OutputError(f"{rrd}: cannot be written ({exc})") from None
    if sinks:
        rec.set_sinks(*sinks, default_blueprint=layout)
    if name:
        rec.send_recording_name(name)
    return rec


def scenario_document(path: str, overrides: Sequence[str] = ()) -> str:
    """The scenario file's text, followed by the command-line overrides as TOML comments."""
    try:
        text = Path(path).read_text(encoding="utf-8")
    except OSError:
        text = f"# {path} (not readable)\n"
    if overrides:
        text += "\n# Command-line overrides applied on top of this file:\n"
        text += "".join(f"#   {item}\n" for item in overrides)
    return text
