"""The paper's figures of merit: information uncertainty H1 (eq. 2) and workload imbalance H2
(eq. 5), area-weighted so that they approximate the integrals of eq. 1 and do not depend on the
sensor count. Plain numpy.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.distance import pdist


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
    return float(np.sum((masses - masses.mean()) ** 2))


def mean_centroid_distance(robots: np.ndarray, centroids: np.ndarray) -> float:
    """Mean of |p_i* - p_i| over the robots (the paper's Fig. 2) [m]."""
    return float(np.mean(np.linalg.norm(centroids - robots, axis=1)))


def min_pair_distance(robots: np.ndarray) -> float:
    """Smallest centre-to-centre distance between two robots [m]; inf with fewer than two.

    Args:
        robots: Shape (n, 2) [m].
    """
    if len(robots) < 2:
        return float("inf")
    return float(pdist(robots).min())
