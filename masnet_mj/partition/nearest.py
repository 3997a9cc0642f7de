"""Each sensor's nearest robot (eq. 3): the brute-force rule and the fast kernels that equal it.

The rule is the argmin of the squared distance, the lowest robot index winning ties
(:func:`nearest_robot_brute_force`). The kernels also return how far each sensor is from a tie
(its *margin*), which :class:`~masnet_mj.partition.PartitionTracker` keeps as a certificate.
Few robots are decided by the rule's own arithmetic in blocks; many by a KD-tree of the robots,
with the sensors whose nearest robots are within rounding of a tie re-decided by the rule.
Plain numpy and scipy.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from masnet_mj.accelerators import BRUTE_FORCE_MAX_ROBOTS

# Two distances closer than this (relative) are re-decided by the exact brute-force rule, so the
# KD-tree's rounding never decides a tie; the tracker also re-decides every such sensor each tick.
TIE_RTOL = 1e-9
# Sensors per broadcast block of the brute force: bounds the (block, n) scratch arrays.
_BLOCK = 8192
# From this many sensors on, _first_minimum beats numpy's argmin along axis 0 (measured with
# 12 robots: they cross near 300 columns).
_FEW_COLUMNS = 256
_DESCENDING_WEIGHTS = np.arange(255, 0, -1, dtype=np.uint8)
_COLUMNS = np.arange(_BLOCK)  # column indices of a brute-force block (at most _BLOCK sensors)


def nearest_robot_brute_force(sensors: np.ndarray, robots: np.ndarray) -> np.ndarray:
    """Reference assignment: argmin of the squared distance, lowest robot index on ties.

    Args:
        sensors: Shape (m, 2) [m].
        robots: Shape (n, 2) [m].

    Returns:
        Robot index per sensor. Shape (m,) int.
    """
    d2 = _squared_distances(sensors, robots)
    return np.argmin(d2, axis=1)  # argmin returns the first minimum: lowest index wins ties


def nearest_robot(sensors: np.ndarray, robots: np.ndarray) -> np.ndarray:
    """Each sensor's nearest robot (eq. 3), ties broken by the lowest robot index.

    Equals :func:`nearest_robot_brute_force` exactly: few robots are decided by the same
    arithmetic in blocks; many robots by a KD-tree of the robots, with the sensors whose two
    nearest robots are within rounding of each other re-decided by the brute-force rule.

    Args:
        sensors: Shape (m, 2) [m].
        robots: Shape (n, 2) [m].

    Returns:
        Robot index per sensor. Shape (m,) int.
    """
    sensors = np.asarray(sensors, dtype=float)
    assignment, _, _ = nearest_two(sensors[:, 0], sensors[:, 1], np.asarray(robots, dtype=float))
    return assignment


def nearest_two(
    sx: np.ndarray, sy: np.ndarray, robots: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Nearest robot per sensor (brute-force rule exactly), margin and nearest distance.

    Args:
        sx: Sensor x. Shape (k,) [m].
        sy: Sensor y. Shape (k,) [m].
        robots: Shape (n, 2) [m].

    Returns:
        Robot index per sensor (shape (k,) int); second-nearest minus nearest distance (shape
        (k,) [m]; inf with one robot, within rounding of 0 on a tie); nearest distance (shape
        (k,) [m]).
    """
    k, n = len(sx), len(robots)
    if n == 1 or k == 0:
        nearest = np.hypot(sx - robots[0, 0], sy - robots[0, 1]) if n == 1 else np.zeros(0)
        return np.zeros(k, dtype=np.intp), np.full(k, np.inf), nearest
    if n > BRUTE_FORCE_MAX_ROBOTS:
        return _nearest_two_kdtree(sx, sy, robots)
    if k > _BLOCK:  # bound the (n, k) scratch arrays
        blocks = [
            _nearest_two_brute_force(sx[i : i + _BLOCK], sy[i : i + _BLOCK], robots)
            for i in range(0, k, _BLOCK)
        ]
        assignment, margin, nearest = (np.concatenate(part) for part in zip(*blocks, strict=True))
        return assignment, margin, nearest
    return _nearest_two_brute_force(sx, sy, robots)


def nearest_three_kdtree(
    sx: np.ndarray, sy: np.ndarray, robots: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Nearest robot (brute-force rule exactly), the second, margin, nearest and third distance.

    Needs at least 3 robots.

    Args:
        sx: Sensor x. Shape (k,) [m].
        sy: Sensor y. Shape (k,) [m].
        robots: Shape (n, 2) [m].

    Returns:
        Nearest and second-nearest robot index (shape (k,) int each); second-nearest minus
        nearest distance (0 near a tie), nearest and third-nearest distance (shape (k,) [m]
        each).
    """
    sensors = np.column_stack([sx, sy])
    dist, idx = cKDTree(robots).query(sensors, k=3)
    first, second = idx[:, 0].astype(np.intp), idx[:, 1].astype(np.intp)
    margin = dist[:, 1] - dist[:, 0]
    near_tie = margin <= TIE_RTOL * (1.0 + dist[:, 1])
    if np.any(near_tie):
        decided = nearest_robot_brute_force(sensors[near_tie], robots)
        second[near_tie] = np.where(first[near_tie] == decided, second[near_tie], first[near_tie])
        first[near_tie] = decided
        margin[near_tie] = 0.0  # a tracker re-decides it at every update
    return first, second, margin, dist[:, 0], dist[:, 2]


def _nearest_two_brute_force(
    sx: np.ndarray, sy: np.ndarray, robots: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    # The same operations, in the same order, as _squared_distances, with the robots along
    # axis 0 where numpy reduces fastest: argmin is the brute-force rule bit for bit, the
    # lowest index winning ties.
    # (In place: the same products and sums, fewer temporaries.)
    d2 = sx - robots[:, 0:1]
    dy = sy - robots[:, 1:2]
    d2 *= d2
    dy *= dy
    d2 += dy
    # (np.minimum.reduce is what ndarray.min calls, without its Python wrapper.)
    smallest = np.minimum.reduce(d2, axis=0)  # each column's d2[best], NaN where argmin has one
    best = _first_minimum(d2, smallest)
    nearest = np.sqrt(smallest)
    d2[best, _COLUMNS[: len(sx)]] = np.inf
    return best, np.sqrt(np.minimum.reduce(d2, axis=0)) - nearest, nearest


def _first_minimum(d2: np.ndarray, smallest: np.ndarray) -> np.ndarray:
    """``d2.argmin(axis=0)`` for at most 255 rows: the row of each column's first minimum.

    numpy's argmin along axis 0 calls its kernel once per column; for many columns it is
    faster to mark each column's minima (a reduction along axis 0 is vectorised), weight them
    n, n - 1, ..., 1 down the rows and take the largest weight: the first minimum, as argmin.
    A column with a NaN has no marked minimum; then argmin decides, NaN first as it does.

    Args:
        d2: Shape (n, k).
        smallest: ``d2.min(axis=0)``. Shape (k,).
    """
    n, k = d2.shape
    if k < _FEW_COLUMNS or n > 255:
        return d2.argmin(axis=0)
    minima = (d2 == smallest).view(np.uint8)
    np.multiply(minima, _DESCENDING_WEIGHTS[-n:, None], out=minima)  # in place: no temporary
    weight = n - np.maximum.reduce(minima, axis=0).astype(np.intp)
    if np.maximum.reduce(weight) >= n:  # a column without a minimum: NaN
        return d2.argmin(axis=0)
    return weight


def _nearest_two_kdtree(
    sx: np.ndarray, sy: np.ndarray, robots: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    sensors = np.column_stack([sx, sy])
    dist, idx = cKDTree(robots).query(sensors, k=2)
    assignment = idx[:, 0].astype(np.intp)
    margin = dist[:, 1] - dist[:, 0]
    near_tie = margin <= TIE_RTOL * (1.0 + dist[:, 1])
    if np.any(near_tie):
        assignment[near_tie] = nearest_robot_brute_force(sensors[near_tie], robots)
        margin[near_tie] = 0.0  # a tracker re-decides it at every update
    return assignment, margin, dist[:, 0]


def _squared_distances(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    dx = a[:, None, 0] - b[None, :, 0]
    dy = a[:, None, 1] - b[None, :, 1]
    return dx * dx + dy * dy
