"""Per-frame components buffered and sent in columns, one ``send_columns`` call per component.

A ``log`` call costs, in Rerun's Python and in its batching thread, about as much for a dozen
points as the whole call does for forty frames of them: the recorder buffers what each frame
logs (positions, strips, colours, class ids) as numpy arrays here and sends every buffered
component as one column of rows at the times of its frames. What the recording holds is the
same rows at the same times as one ``log`` per frame would give (``tests/test_recording_buffer.py``
reads both back), only in fewer, larger chunks.
"""

from __future__ import annotations

from collections.abc import Callable
from enum import Enum
from typing import Any, NamedTuple

import numpy as np
import rerun as rr

from masnet_mj.recording.arrow import strips


class Component(Enum):
    """A component a frame logs: its descriptor, and how a column's values become a batch."""

    POSITIONS = (rr.Points2D.descriptor_positions(), rr.components.Position2DBatch)
    POINT_COLORS = (rr.Points2D.descriptor_colors(), rr.components.ColorBatch)
    CLASS_IDS = (rr.Points2D.descriptor_class_ids(), rr.components.ClassIdBatch)
    STRIPS = (rr.LineStrips2D.descriptor_strips(), rr.components.LineStrip2DBatch)
    STRIP_COLORS = (rr.LineStrips2D.descriptor_colors(), rr.components.ColorBatch)

    @property
    def descriptor(self) -> rr.ComponentDescriptor:
        return self.value[0]  # type: ignore[no-any-return]

    @property
    def batch(self) -> Callable[[Any], rr.ComponentBatchLike]:
        return self.value[1]  # type: ignore[no-any-return]


class _Row(NamedTuple):
    #: Index of the row's frame in the buffer's frames.
    frame: int
    #: The row's instances (points, colours, class ids), or for strips their vertices.
    values: np.ndarray
    #: Strips only: the vertex count of each strip. Shape (k,) int.
    lengths: np.ndarray | None


def time_indexes(ticks: np.ndarray, times: np.ndarray) -> list[rr.TimeColumn]:
    """The two timelines of rows: ``tick`` and ``sim_time``, as ``set_time`` would set them.

    Args:
        ticks: Control ticks. Shape (k,) int.
        times: Simulated times. Shape (k,) [s].
    """
    # Rounded to the nanosecond as set_time rounds; TimeColumn truncates float arrays (0.29 s
    # would be 289999999 ns).
    nanos = np.round(np.asarray(times, dtype=float) * 1e9).astype(np.int64)
    return [
        rr.TimeColumn("tick", sequence=np.asarray(ticks, dtype=np.int64)),
        rr.TimeColumn("sim_time", duration=nanos.astype("timedelta64[ns]")),
    ]


class ColumnBuffer:
    """Rows of (entity, component), buffered until :meth:`send`: call :meth:`frame` to start
    a frame, then :meth:`add` each of its components."""

    def __init__(self) -> None:
        self._frames: list[tuple[int, float]] = []
        self._rows: dict[tuple[str, Component], list[_Row]] = {}

    def __len__(self) -> int:
        """The number of buffered rows, all components together."""
        return sum(len(rows) for rows in self._rows.values())

    def frame(self, tick: int, time: float) -> None:
        """Start a frame: the rows added next are at this tick and simulated time [s]."""
        self._frames.append((tick, time))

    def add(
        self,
        path: str,
        component: Component,
        values: np.ndarray,
        lengths: np.ndarray | None = None,
    ) -> None:
        """Buffer the current frame's row of a component; values are kept, not copied.

        Args:
            path: Entity path.
            component: Which component.
            values: The row's instances, shape (k, ...): positions (k, 2) [m], colours (k, 3)
                uint8, class ids (k,); for :attr:`Component.STRIPS` every strip's vertices one
                strip after the other, shape (sum(lengths), 2) [m].
            lengths: For strips, the vertex count of each strip. Shape (k,) int.
        """
        if not self._frames:
            raise ValueError("no frame started: call frame(tick, time) first")
        if component is Component.STRIPS and lengths is None:
            raise ValueError("strips need the vertex count of each strip (lengths)")
        row = _Row(len(self._frames) - 1, values, lengths)
        self._rows.setdefault((path, component), []).append(row)

    def send(self, rec: rr.RecordingStream) -> None:
        """Send every buffered component as one column, then forget it.

        A component is forgotten once it was sent, so an interruption (Ctrl-C) leaves what was
        not sent yet to the next call.
        """
        if not self._frames:
            return
        ticks, times = (np.array(column) for column in zip(*self._frames, strict=True))
        every_frame = time_indexes(ticks, times)
        for key in list(self._rows):
            path, component = key
            rows = self._rows[key]
            if len(rows) == len(ticks):
                indexes = every_frame
            else:
                frames = [row.frame for row in rows]
                indexes = time_indexes(ticks[frames], times[frames])
            rec.send_columns(path, indexes=indexes, columns=[_column(component, rows)])
            del self._rows[key]
        self._frames = []


def _column(component: Component, rows: list[_Row]) -> rr.ComponentColumn:
    """The rows' values as one batch, partitioned into the rows."""
    values = np.concatenate([row.values for row in rows])
    if component is Component.STRIPS:
        per_row = [row.lengths for row in rows]
        counts = [len(lengths) for lengths in per_row]  # type: ignore[arg-type]
        batch = component.batch(strips(values, np.concatenate(per_row)))  # type: ignore[arg-type]
    else:
        counts = [len(row.values) for row in rows]
        batch = component.batch(values)
    return rr.ComponentColumn(component.descriptor, batch, lengths=counts)
