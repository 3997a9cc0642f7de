"""The recorder: an observer of the run that logs one frame per logging slot.

A :class:`Recorder` receives every control tick's :class:`~masnet_mj.tick.TickState` and logs
a frame at the logging rate (``hz`` of simulated time, 20 by default), independent of the
control rate, and at the final state. It reads only :class:`~masnet_mj.tick.RunInfo` and the
tick states, so a recorded run is the same run as an unrecorded one. A frame carries only what
moved; what changes rarely (heat map, mode colours, trails, sensor classes) is re-logged only
when it changed. What a frame logs is buffered and sent in columns (:mod:`.buffer`, and the
scalar series from :mod:`.columns`), every ``SERIES_FLUSH_ROWS`` frames and at :meth:`close`;
only the heat maps, camera frames and fleet events are logged as they come.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np
import rerun as rr

from masnet_mj.naming import robot_name
from masnet_mj.placement import grid_sensors
from masnet_mj.recording.buffer import ColumnBuffer, Component, time_indexes
from masnet_mj.recording.columns import SERIES, Row, columns
from masnet_mj.recording.static import FIELD_PIXELS, log_static
from masnet_mj.recording.stream import scenario_document
from masnet_mj.recording.styles import MODE_COLORS, MODE_FAILED, Z_FIELD, heat_colors

if TYPE_CHECKING:
    from masnet_mj.tick import DensitySample, RunInfo, TickState

#: Default logging rate [Hz of simulated time].
DEFAULT_HZ = 20.0
#: A trail gains a vertex once its robot is this far [m] from the previous vertex (half a
#: hull radius), so a trail grows with the distance travelled, not with the run's length.
TRAIL_STEP = 0.01
#: The cells are re-logged once a robot has moved this far [m] since they last were (a tenth
#: of a hull radius, under the width of a cell's outline), or on the last frame: computing
#: them is the largest part of a frame.
CELL_RELOG_DISTANCE = 0.002
#: Frames are buffered and sent with send_columns once this many have gathered.
SERIES_FLUSH_ROWS = 40


class Recorder:
    """Logs a run to a Rerun recording stream; pass it to ``Simulation.run(observers=[...])``.

    The static data (arena, sensors, eternal graph, scenario, styling; see :mod:`.static`) is
    logged on construction. Call :meth:`close` after the run, also after an interrupted one:
    it sends the buffered series and flushes, which leaves a complete recording.

    Args:
        info: The static description of the run to be recorded (``Simulation.info``).
        stream: Where to log; see :func:`.stream.open_stream`.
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
        self.n = info.n_robots
        self.hz = hz
        self.rate = info.scenario.control.rate
        self.frames = frames
        self.threshold = info.scenario.field.threshold
        # Row r of the heat map is y = (r + 0.5) / FIELD_PIXELS * size: image row 0 is y ~ 0.
        self._pixels = grid_sensors(FIELD_PIXELS, FIELD_PIXELS, size=info.arena_size)
        # A source that moved this far [m] (a pixel) since the last heat map makes a new one.
        self._field_relog_distance = info.arena_size / FIELD_PIXELS
        self._field_vmax: float | None = None
        self._field_sources: np.ndarray | None = None
        self._last_slot = -1
        self._modes = np.zeros(self.n, dtype=int)
        self._modes_logged: np.ndarray | None = None
        self._trail = np.zeros((self.n, 256, 2))
        self._trail_len = np.zeros(self.n, dtype=int)
        self._trail_logged: np.ndarray | None = None
        self._cells_positions: np.ndarray | None = None
        self._working: np.ndarray | None = None
        self._lost = [0, 0]
        self._buffer = ColumnBuffer()
        self._at = (0, 0.0)  # the (tick, time) of the frame being logged
        self._assignment_logged: np.ndarray | None = None
        self._assignment_seen: np.ndarray | None = None
        self._rows: list[Row] = []
        self._series_sent = dict.fromkeys(SERIES, 0)
        if scenario_text is None:
            scenario_text = scenario_document(info.scenario.path)
        log_static(stream, info, scenario_text)

    # ----------------------------------------------------------------------------------------
    # Per tick.

    def __call__(self, state: TickState) -> None:
        """Observe one control tick; log it if a logging slot has started (or it is the last)."""
        self._modes = state.targets.modes
        if state.working is not None:
            self._modes = np.where(state.working, self._modes, MODE_FAILED)
            self._log_fleet_changes(state)
        self._extend_trails(state.positions)
        # Over a [network]: what was lost since the last frame (messages, readings).
        self._lost[0] += int(state.extra.get("messages_lost", 0))
        self._lost[1] += int(state.extra.get("readings_lost", 0))
        # Logging slot of this tick; the epsilon absorbs rounding of tick * hz / rate.
        slot = math.floor(state.tick * self.hz / self.rate + 1e-9)
        if slot <= self._last_slot and not state.final:
            return
        self._last_slot = slot
        self.log_tick(state)

    def log_tick(self, state: TickState) -> None:
        """Buffer one frame of the arena and one row of the series."""
        self._at = (state.tick, state.time)
        self._buffer.frame(state.tick, state.time)
        positions = state.positions
        if state.field is not None:
            self.log_field(state.field)
        self.log_robots(positions)
        self.log_discrete_cells(state.partition.assignment)
        targets = state.targets.positions
        for path, points in (
            ("arena/robots", positions),
            ("arena/sources", state.sources),
            ("arena/centroids", state.partition.centroids),
            ("arena/targets", targets),
        ):
            self._add(path, Component.POSITIONS, points)
        self._add_segments("arena/target_segments", positions, targets)
        self.log_cells(state)
        self.log_links(positions, state.temporary_links)
        if state.believed is not None:
            self.log_beliefs(state)
        if self.frames is not None:
            self._set_time()
            self.rec.log("camera/top_down", rr.Image(self.frames()).compress(jpeg_quality=85))
        # One tuple, appended in one step: a Ctrl-C between two statements never leaves the
        # series columns of unequal length.
        self._rows.append(
            Row(
                state.tick,
                state.time,
                state.h1,
                state.h2,
                state.mean_centroid_distance,
                state.encroaching,
                state.partition.masses.copy(),
            )
        )
        if len(self._rows) >= SERIES_FLUSH_ROWS:
            self.flush_frames()
            self.flush_series()

    def _add(
        self, path: str, component: Component, values: np.ndarray, lengths: np.ndarray | None = None
    ) -> None:
        """Buffer a component of the frame being logged."""
        self._buffer.add(path, component, values, lengths)

    def _add_segments(self, path: str, a: np.ndarray, b: np.ndarray) -> None:
        """Buffer two-point strips from a[k] to b[k], each shape (k, 2) [m]."""
        vertices = np.stack([a, b], axis=1).reshape(-1, 2)
        self._add(path, Component.STRIPS, vertices, np.full(len(a), 2))

    def _set_time(self) -> None:
        """The stream's time, for what is logged rather than buffered."""
        self.rec.set_time("tick", sequence=self._at[0])
        self.rec.set_time("sim_time", duration=self._at[1])

    def log_field(self, field: DensitySample) -> None:
        """Re-log the heat map if a source moved by a pixel since the last one, or the gas
        evolves (``gas.model = "neutralization"``)."""
        sources = field.sources
        moved = (
            getattr(field, "evolving", False)
            or self._field_sources is None
            or bool(
                np.max(np.linalg.norm(sources - self._field_sources, axis=1))
                >= self._field_relog_distance
            )
        )
        if not moved:
            return
        self._field_sources = sources.copy()
        phi = field.sample(self._pixels)
        if self._field_vmax is None or getattr(field, "evolving", False):
            # A fixed scale for the whole run, so colours compare across time (a gas that
            # leaks from nothing raises it to the most seen so far).
            self._field_vmax = max(self._field_vmax or 0.0, float(phi.max()))
        image = heat_colors(phi, self.threshold, self._field_vmax)
        self._set_time()
        self.rec.log(
            "arena/field",
            rr.Image(image.reshape(FIELD_PIXELS, FIELD_PIXELS, 3), draw_order=Z_FIELD),
        )

    def log_beliefs(self, state: TickState) -> None:
        """Over a [network]: each robot's believed centroid beside its true one, the error
        between them, and a line in ``events`` for the messages and readings lost since the
        last frame."""
        assert state.believed is not None
        believed, true = state.believed.centroids, state.partition.centroids
        self._add("arena/believed_centroids", Component.POSITIONS, believed)
        self._add_segments("arena/belief_errors", true, believed)
        messages, readings = self._lost
        self._lost = [0, 0]
        if messages or readings:
            self._set_time()
            self.rec.log(
                "events",
                rr.TextLog(
                    f"t = {state.time:g} s: {messages} robot messages and {readings} readings "
                    f"lost since the last frame"
                ),
            )

    def _log_fleet_changes(self, state: TickState) -> None:
        """A line in ``events`` when robots fail or join (a fault event), at its time."""
        assert state.working is not None
        before = self._working if self._working is not None else np.ones_like(state.working)
        failed = np.flatnonzero(before & ~state.working)
        joined = np.flatnonzero(~before & state.working)
        self._working = state.working.copy()
        if not (len(failed) or len(joined)):
            return
        self._at = (state.tick, state.time)
        self._set_time()
        for robots, what in ((failed, "failed"), (joined, "joined")):
            if len(robots):
                names = ", ".join(robot_name(int(i)) for i in robots)
                self.rec.log("events", rr.TextLog(f"t = {state.time:g} s: {names} {what}"))

    def log_robots(self, positions: np.ndarray) -> None:
        """Robots coloured by mode (the colours only when a mode changed), and their trails."""
        if self._modes_logged is None or not np.array_equal(self._modes, self._modes_logged):
            self._modes_logged = self._modes.copy()
            colors = MODE_COLORS[self._modes]
            self._add("arena/robots", Component.POINT_COLORS, colors)
            self._add("arena/target_segments", Component.STRIP_COLORS, colors)
        # Trails change only when one gains a vertex. Their ends lag the robots by less than
        # TRAIL_STEP, which is under the hull radius: the gap is hidden beneath the robot.
        if self._trail_logged is not None and np.array_equal(self._trail_len, self._trail_logged):
            return
        self._trail_logged = self._trail_len.copy()
        keep = np.arange(self._trail.shape[1])[None, :] < self._trail_len[:, None]
        self._add("arena/trails", Component.STRIPS, self._trail[keep], self._trail_logged)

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
        self._assignment_logged = assignment.astype(np.uint16)
        self._add("arena/sensors", Component.CLASS_IDS, self._assignment_logged)

    def log_cells(self, state: TickState) -> None:
        """The cells (:attr:`TickState.cells`), when a robot moved by CELL_RELOG_DISTANCE.

        The state's cells are computed only then (:attr:`TickState.cells` is lazy); None, when
        robots coincide, logs nothing.
        """
        last = self._cells_positions
        if last is not None and not state.final:
            moved = np.max(np.abs(state.positions - last)) if len(last) else 0.0
            if moved < CELL_RELOG_DISTANCE:
                return
        cells = state.cells
        if cells is None:
            return
        self._cells_positions = state.positions.copy()
        drawn = [cell for cell in cells if len(cell)]  # an empty (power) cell has no outline
        closed = np.concatenate([np.concatenate([cell, cell[:1]]) for cell in drawn])
        lengths = np.array([len(cell) + 1 for cell in drawn])
        self._add("arena/cells", Component.STRIPS, closed, lengths)

    def log_links(self, positions: np.ndarray, temporary: np.ndarray) -> None:
        """Eternal and temporary links between the robots' current positions.

        Args:
            positions: Robot positions. Shape (n, 2) [m].
            temporary: Robot pairs linked this tick. Shape (p, 2) int.
        """
        eternal = self.info.eternal_links
        if not len(eternal) and not len(temporary):
            return
        self._add_segments(
            "arena/links/eternal", positions[eternal[:, 0]], positions[eternal[:, 1]]
        )
        # reshape: an empty list of pairs has shape (0,), not (0, 2).
        temporary = np.asarray(temporary, dtype=np.intp).reshape(-1, 2)
        self._add_segments(
            "arena/links/temporary", positions[temporary[:, 0]], positions[temporary[:, 1]]
        )

    def _extend_trails(self, positions: np.ndarray) -> None:
        last = self._trail[np.arange(self.n), np.maximum(self._trail_len - 1, 0)]
        grow = (self._trail_len == 0) | (np.linalg.norm(positions - last, axis=1) >= TRAIL_STEP)
        if not np.any(grow):
            return
        if self._trail_len.max() + 1 > self._trail.shape[1]:
            # Full: double the capacity, so a long run copies its trails O(log length) times.
            self._trail = np.concatenate([self._trail, np.zeros_like(self._trail)], axis=1)
        idx = np.flatnonzero(grow)
        self._trail[idx, self._trail_len[idx]] = positions[idx]
        self._trail_len[idx] += 1

    # ----------------------------------------------------------------------------------------
    # Series and closing.

    def flush_frames(self) -> None:
        """Send the buffered frames' components (positions, strips, colours, class ids)."""
        self._buffer.send(self.rec)

    def flush_series(self) -> None:
        """Send the buffered scalar rows in columns (one send_columns call per series).

        Each series remembers how many rows it has sent, so a Ctrl-C between two calls leaves
        the others to be sent by the next flush (at close) without sending any row twice.
        """
        start = min(self._series_sent.values())
        if start == len(self._rows):
            return
        ticks, times, values = columns(self._rows[start:])
        for path in SERIES:
            first = self._series_sent[path] - start
            if first == len(ticks):
                continue
            self.rec.send_columns(
                path,
                indexes=time_indexes(ticks[first:], times[first:]),
                columns=rr.Scalars.columns(scalars=values[path][first:]),
            )
            self._series_sent[path] = len(self._rows)
        sent = min(self._series_sent.values())
        if sent:
            del self._rows[:sent]
            for path in SERIES:
                self._series_sent[path] -= sent

    def close(self) -> str | None:
        """Send what is buffered and flush the stream; the recording is then complete.

        Returns:
            None, or in one line why the recording could not be delivered (a viewer that
            could not be reached, a full disk). It never raises, so that the run's own files
            are still written.
        """
        try:
            self.flush_frames()
            self.flush_series()
            self.rec.flush()
        except (RuntimeError, OSError) as exc:
            return f"recording not completed: {str(exc).splitlines()[0] if str(exc) else exc}"
        finally:
            self.rec.disconnect()
        return None
