"""The paper's figures of merit: information uncertainty H1 (eq. 2) and workload imbalance H2
(eq. 5), area-weighted so that they approximate the integrals of eq. 1 and do not depend on the
sensor count. Plain numpy.
"""

from __future__ import annotations

import functools
import math

import numpy as np
from scipy.spatial import cKDTree

from masnet_mj.accelerators import PAIRWISE_MAX_ROBOTS


def information_uncertainty(
    sensors: np.ndarray,
    readings: np.ndarray,
    robots: np.ndarray,
    assignment: np.ndarray,
    cell_area: float,
) -> float:
    """H1 = sum_i sum_{j in V_i} |q_j - p_i|^2 phi(q_j) Delta A (eq. 2 times Delta A).

    Args:
        sensors: Shape (m, 2) [m].
        readings: Shape (m,) [density].
        robots: Shape (n, 2) [m].
        assignment: Robot index per sensor. Shape (m,) int.
        cell_area: Delta A [m^2].

    Returns:
        H1 [density m^4].
    """
    diff = sensors - robots[assignment]
    return float(np.sum((diff[:, 0] ** 2 + diff[:, 1] ** 2) * readings) * cell_area)


def workload_imbalance(masses: np.ndarray) -> float:
    """H2 = sum_i (M_i - mean(M))^2 (eq. 5).

    Args:
        masses: Workloads M_i. Shape (n,) [density m^2].
    """
    # (np.add.reduce: what ndarray.sum calls, without its Python wrapper; called every tick.)
    deviation = masses - np.add.reduce(masses) / len(masses)
    return float(deviation @ deviation)


def mean_centroid_distance(robots: np.ndarray, centroids: np.ndarray) -> float:
    """Mean of |p_i* - p_i| over the robots (the paper's Fig. 2) [m]."""
    d = centroids - robots
    return float(np.add.reduce(np.hypot(d[:, 0], d[:, 1]))) / len(d)


def pairwise(n: int) -> bool:
    """Whether :func:`min_pair_distance` of n robots takes every pair's x*x + y*y (no KD-tree):
    then any computation of the same pairs' x*x + y*y, min, then sqrt, gives its float."""
    return n <= PAIRWISE_MAX_ROBOTS


def min_pair_distance(robots: np.ndarray) -> float:
    """Smallest centre-to-centre distance between two robots [m]; inf with fewer than two.

    Args:
        robots: Shape (n, 2) [m].
    """
    n = len(robots)
    if n < 2:
        return float("inf")
    if n > PAIRWISE_MAX_ROBOTS:
        distances, _ = cKDTree(robots).query(robots, k=2)
        return float(distances[:, 1].min())
    # All pairs at once; called every tick, so a few array operations rather than pdist,
    # whose per-call overhead is larger than the whole computation for a dozen robots.
    dx = robots[:, 0:1] - robots[:, 0]
    dy = robots[:, 1:2] - robots[:, 1]
    d2 = dx * dx + dy * dy
    d2 += _self_pairs(n)  # a robot is no pair with itself: inf on the diagonal, 0 elsewhere
    # math.sqrt and np.sqrt are both correctly rounded: the same float, without numpy's
    # per-call overhead.
    return math.sqrt(np.minimum.reduce(d2, axis=None))


@functools.lru_cache(maxsize=8)
def _self_pairs(n: int) -> np.ndarray:
    """inf on the diagonal, +0.0 elsewhere (d2 + 0.0 is d2, d2 >= 0). Shape (n, n)."""
    diagonal = np.zeros((n, n))
    diagonal.flat[:: n + 1] = np.inf
    diagonal.flags.writeable = False
    return diagonal
