"""Per-robot targets, as every policy returns them, and the robot modes. Plain numpy."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

#: Robot modes, as recorded per tick (their sum is the number of robots encroaching).
MODE_CVT = 0
MODE_ENCROACH = 1


class Targets(NamedTuple):
    """What each robot drives to this tick.

    Attributes:
        positions: Target positions. Shape (n, 2) [m].
        gains: Factor on kp for each robot (1 for CVT, the encroach gain when encroaching).
            Shape (n,).
        modes: MODE_CVT or MODE_ENCROACH. Shape (n,) int.
        leaders: The neighbour m with the largest workload (the robot itself under CVT).
            Shape (n,) int.
    """

    positions: np.ndarray
    gains: np.ndarray
    modes: np.ndarray
    leaders: np.ndarray


def cvt_targets(centroids: np.ndarray) -> Targets:
    """Algorithm 1: every robot drives to its cell's centroid.

    Args:
        centroids: p_i*. Shape (n, 2) [m].
    """
    return plain_targets(centroids)


def plain_targets(points: np.ndarray) -> Targets:
    """Every robot drives to its point at the full gain, in CVT mode, its own leader (no
    encroaching): Algorithm 1's targets, and any decision made outside the policies.

    Args:
        points: The targets. Shape (n, 2) [m]; copied.
    """
    n = len(points)
    return Targets(
        positions=points.copy(),
        gains=np.ones(n),
        modes=np.full(n, MODE_CVT),
        leaders=np.arange(n),
    )
