"""The per-frame fast path: component batches built straight from numpy as Arrow arrays.

Building an archetype (``rr.Points2D(...)``, whose ``from_fields`` walks every field) costs
more in Python than the conversion itself, on every log call; line strips of varying length
built through Rerun's own converter cost a Python loop per strip. The functions here give the
same Arrow arrays and descriptors as the archetypes (``tests/test_recording_arrow.py`` checks
it) for the one component a frame sends.
"""

from __future__ import annotations

import numpy as np
import pyarrow as pa
import rerun as rr

# The Arrow type of a batch of 2D line strips, taken from Rerun itself.
_STRIPS_TYPE = rr.components.LineStrip2DBatch([[[0.0, 0.0], [1.0, 1.0]]]).as_arrow_array().type
_POSITIONS = rr.Points2D.descriptor_positions()
_STRIPS = rr.LineStrips2D.descriptor_strips()


def strips(points: np.ndarray, lengths: np.ndarray) -> pa.Array:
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


def segments(a: np.ndarray, b: np.ndarray) -> pa.Array:
    """Two-point strips from a[k] to b[k], as line strips (see :func:`strips`).

    Args:
        a: Start points. Shape (k, 2) [m].
        b: End points. Shape (k, 2) [m].
    """
    return strips(np.stack([a, b], axis=1).reshape(-1, 2), np.full(len(a), 2))


def points(positions: np.ndarray) -> list[rr.DescribedComponentBatch]:
    """The positions component of Points2D. positions: Shape (k, 2) [m]."""
    return [rr.components.Position2DBatch(positions).described(_POSITIONS)]


def line_strips(array: pa.Array) -> list[rr.DescribedComponentBatch]:
    """The strips component of LineStrips2D, from :func:`strips` or :func:`segments`."""
    return [rr.components.LineStrip2DBatch(array).described(_STRIPS)]
