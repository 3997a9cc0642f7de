"""Buffered columns read back as the rows that one ``log`` call per frame gives."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pyarrow as pa
import pytest
import rerun as rr
from rrd_helpers import Recording

from masnet_mj.recording import open_stream
from masnet_mj.recording.buffer import ColumnBuffer, Component, time_indexes

FRAMES = 7  # frames per recording, sent in two columns (after frame 3 and at the end)


def _frame(k: int, rng: np.random.Generator) -> dict[str, tuple]:
    """One frame: per entity, (archetype fields for log, (component, values, lengths))."""
    positions = rng.uniform(0.0, 1.0, (5, 2))
    colors = rng.integers(0, 256, (5, 3), dtype=np.uint8)
    class_ids = rng.integers(0, 5, 9).astype(np.uint16)
    # Strips of varying number and length, none at all on frame 2.
    lengths = rng.integers(1, 6, 0 if k == 2 else k + 1)
    vertices = rng.uniform(0.0, 1.0, (int(lengths.sum()), 2))
    split = np.split(vertices, np.cumsum(lengths)[:-1]) if len(lengths) else []
    return {
        "points": (
            rr.Points2D.from_fields(positions=positions, colors=colors),
            [(Component.POSITIONS, positions, None), (Component.POINT_COLORS, colors, None)],
        ),
        "sensors": (
            rr.Points2D.from_fields(class_ids=class_ids),
            [(Component.CLASS_IDS, class_ids, None)],
        ),
        "strips": (
            rr.LineStrips2D.from_fields(strips=split, colors=colors[: len(lengths)]),
            [
                (Component.STRIPS, vertices, lengths),
                (Component.STRIP_COLORS, colors[: len(lengths)], None),
            ],
        ),
    }


def _record(path: Path, buffered: bool) -> Recording:
    rec = open_stream(rrd=path)
    buffer = ColumnBuffer()
    rng = np.random.default_rng(0)
    for k in range(FRAMES):
        # 0.29 s * 1e9 is 289999999.99999994: the nanoseconds are rounded as set_time rounds.
        tick, time = 3 * k, 0.29 * k
        buffer.frame(tick, time)
        for entity, (archetype, components) in _frame(k, rng).items():
            if buffered:
                for component, values, lengths in components:
                    buffer.add(entity, component, values, lengths)
            else:
                rec.set_time("tick", sequence=tick)
                rec.set_time("sim_time", duration=time)
                rec.log(entity, archetype)
        if k == 3:
            buffer.send(rec)
    buffer.send(rec)
    assert len(buffer) == 0
    rec.flush()
    rec.disconnect()
    return Recording(path)


@pytest.mark.parametrize(
    ("entity", "component"),
    [
        ("/points", "Points2D:positions"),
        ("/points", "Points2D:colors"),
        ("/sensors", "Points2D:class_ids"),
        ("/strips", "LineStrips2D:strips"),
        ("/strips", "LineStrips2D:colors"),
    ],
)
def test_buffered_columns_read_back_as_the_logged_rows(
    tmp_path: Path, entity: str, component: str
) -> None:
    logged = _record(tmp_path / "logged.rrd", buffered=False).rows(entity, component)
    buffered = _record(tmp_path / "buffered.rrd", buffered=True).rows(entity, component)
    np.testing.assert_array_equal(buffered[0], logged[0])  # ticks
    np.testing.assert_array_equal(buffered[1], logged[1])  # sim_time
    assert len(logged[0]) == FRAMES
    assert buffered[2] == logged[2]


def test_buffered_strips_need_their_lengths() -> None:
    buffer = ColumnBuffer()
    buffer.frame(0, 0.0)
    with pytest.raises(ValueError) as caught:
        buffer.add("strips", Component.STRIPS, np.zeros((2, 2)))
    assert str(caught.value) == "strips need the vertex count of each strip (lengths)"


def test_a_row_needs_a_frame() -> None:
    with pytest.raises(ValueError) as caught:
        ColumnBuffer().add("points", Component.POSITIONS, np.zeros((2, 2)))
    assert str(caught.value) == "no frame started: call frame(tick, time) first"


def test_time_indexes_round_to_the_nanosecond_as_set_time() -> None:
    ticks, times = np.array([0, 29]), np.array([0.0, 0.29])
    tick, sim_time = time_indexes(ticks, times)
    assert tick.as_arrow_array().to_pylist() == [0, 29]
    assert sim_time.as_arrow_array().cast(pa.int64()).to_pylist() == [0, 290_000_000]
