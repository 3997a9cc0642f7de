"""The Arrow fast path builds exactly the line strips that Rerun's archetype builds."""

from __future__ import annotations

import numpy as np
import pyarrow as pa
import rerun as rr

from masnet_mj.recording.arrow import strips


def archetype_batch(archetype: rr.AsComponents, descriptor: rr.ComponentDescriptor) -> tuple:
    """(descriptor, Arrow array) of the archetype's component with that descriptor."""
    (batch,) = [
        b for b in archetype.as_component_batches() if b.component_descriptor() == descriptor
    ]
    return batch.component_descriptor(), batch.as_arrow_array()


def fast_batch(array: pa.Array) -> tuple:
    """(descriptor, Arrow array) of the strips component built from array."""
    batch = rr.components.LineStrip2DBatch(array).described(rr.LineStrips2D.descriptor_strips())
    return batch.component_descriptor(), batch.as_arrow_array()


def segments(a: np.ndarray, b: np.ndarray) -> pa.Array:
    """Two-point strips from a[k] to b[k], as the recorder builds links and target segments."""
    return strips(np.stack([a, b], axis=1).reshape(-1, 2), np.full(len(a), 2))


def assert_same(fast: tuple, reference: tuple) -> None:
    assert fast[0] == reference[0]
    assert fast[1].type == reference[1].type
    assert fast[1].equals(reference[1]), (fast[1], reference[1])


def test_strips_of_varying_length_equal_linestrips2d() -> None:
    rng = np.random.default_rng(1)
    lengths = np.array([5, 2, 7, 1, 3])
    vertices = rng.uniform(0.0, 1.0, size=(lengths.sum(), 2))
    split = np.split(vertices, np.cumsum(lengths)[:-1])
    reference = archetype_batch(rr.LineStrips2D(split), rr.LineStrips2D.descriptor_strips())
    assert_same(fast_batch(strips(vertices, lengths)), reference)


def test_segments_equal_two_point_linestrips2d() -> None:
    rng = np.random.default_rng(2)
    a, b = rng.uniform(0.0, 1.0, size=(2, 9, 2))
    pairs = np.stack([a, b], axis=1)  # (9, 2 points, 2)
    reference = archetype_batch(rr.LineStrips2D(pairs), rr.LineStrips2D.descriptor_strips())
    assert_same(fast_batch(segments(a, b)), reference)


def test_no_segments_equal_empty_linestrips2d() -> None:
    empty = np.zeros((0, 2))
    reference = archetype_batch(rr.LineStrips2D([]), rr.LineStrips2D.descriptor_strips())
    fast = fast_batch(segments(empty, empty))
    assert_same(fast, reference)
    assert len(fast[1]) == 0


def test_strips_are_float32_vertices_at_the_given_offsets() -> None:
    vertices = np.arange(12, dtype=float).reshape(6, 2)
    array = strips(vertices, np.array([2, 4]))
    assert isinstance(array, pa.ListArray)
    assert array.offsets.to_pylist() == [0, 2, 6]
    assert array.to_pylist()[1] == vertices[2:].astype(np.float32).tolist()
