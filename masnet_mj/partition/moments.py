"""The moments of the cells of a partition, summed from per-sensor weights.

Per cell: the sum of phi, phi x, phi y, phi |x|^2 (coordinates from an origin) and the count of
positive readings; enough for the cell's mass, centroid (eq. 7) and share of H1 (eq. 2). Used
by :class:`~masnet_mj.partition.PartitionTracker`. Plain numpy.
"""

from __future__ import annotations

import numpy as np

#: Moments per cell: phi, phi x, phi y, phi |x|^2 and the count of positive readings.
N_MOMENTS = 5
_COLUMNS = np.arange(N_MOMENTS)


def moment_weights(readings: np.ndarray, rel: np.ndarray) -> np.ndarray:
    """Each sensor's contribution to its cell's moments. Shape (m, 5).

    Args:
        readings: phi per sensor. Shape (m,) [density].
        rel: Sensor positions from the moments' origin. Shape (m, 2) [m].
    """
    readings = np.asarray(readings, dtype=float)
    weights = np.empty((len(readings), N_MOMENTS))
    weights[:, 0] = readings
    weights[:, 1:3] = readings[:, None] * rel
    weights[:, 3] = readings * (rel[:, 0] ** 2 + rel[:, 1] ** 2)
    weights[:, 4] = readings > 0.0
    return weights


def cell_sums(assignment: np.ndarray, weights: np.ndarray, n: int) -> np.ndarray:
    """Per-cell sums of the weight columns: shape (n, 5) from (m,) cells and (m, 5) weights."""
    bins = (assignment[:, None] * N_MOMENTS + _COLUMNS).ravel()
    sums = np.bincount(bins, weights=weights.ravel(), minlength=n * N_MOMENTS)
    return sums.reshape(n, N_MOMENTS)


def cell_moves(old: np.ndarray, new: np.ndarray, weights: np.ndarray, n: int) -> np.ndarray:
    """Change of the per-cell sums when sensors of these weights move from old to new cells."""
    return cell_sums(np.concatenate((old, new)), np.concatenate((-weights, weights)), n)
