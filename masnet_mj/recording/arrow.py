"""Line strips of varying length built straight from numpy as one Arrow array.

Rerun's own converter for line strips costs a Python loop per strip; :func:`strips` gives the
same Arrow array (``tests/test_recording_arrow.py`` checks it against ``rr.LineStrips2D``) with
array operations only. The recorder's buffered columns (:mod:`.buffer`) build every strip
component with it.
"""

from __future__ import annotations

import numpy as np
import pyarrow as pa
import rerun as rr

# The Arrow type of a batch of 2D line strips, taken from Rerun itself.
_STRIPS_TYPE = rr.components.LineStrip2DBatch([[[0.0, 0.0], [1.0, 1.0]]]).as_arrow_array().type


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
