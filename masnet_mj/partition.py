"""Discrete Voronoi partition of the sensors (eq. 3), cell masses (eq. 4) and centroids (eq. 7).

Each sensor reports to its nearest robot; the groups of sensors are the discrete Voronoi cells.
No cell boundary is ever computed (paper section 2.2). Plain numpy and scipy.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from scipy.spatial import cKDTree

# Two distances closer than this (relative) are re-decided by the exact brute-force rule, so the
# KD-tree's rounding never decides a tie.
_TIE_RTOL = 1e-9


class Partition(NamedTuple):
    """The discrete Voronoi partition of the sensors.

    Attributes:
        assignment: Index of the robot each sensor reports to. Shape (m,) int.
        masses: Workload M_i of each cell, sum of readings times cell_area. Shape (n,).
        centroids: Density-weighted centroid p_i* of each cell; a robot's own position when its
            cell has no mass. Shape (n, 2) [m].
    """

    assignment: np.ndarray
    masses: np.ndarray
    centroids: np.ndarray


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

    A KD-tree of the robots answers most sensors; the few whose two nearest robots are within
    rounding of each other are decided by the brute-force rule, so the result equals
    :func:`nearest_robot_brute_force` exactly.

    Args:
        sensors: Shape (m, 2) [m].
        robots: Shape (n, 2) [m].

    Returns:
        Robot index per sensor. Shape (m,) int.
    """
    n = len(robots)
    if n == 1:
        return np.zeros(len(sensors), dtype=np.intp)
    dist, idx = cKDTree(robots).query(sensors, k=2)
    assignment = idx[:, 0].astype(np.intp)
    near_tie = dist[:, 1] - dist[:, 0] <= _TIE_RTOL * (1.0 + dist[:, 1])
    if np.any(near_tie):
        assignment[near_tie] = nearest_robot_brute_force(sensors[near_tie], robots)
    return assignment


def partition(
    sensors: np.ndarray,
    readings: np.ndarray,
    robots: np.ndarray,
    cell_area: float,
    assignment: np.ndarray | None = None,
) -> Partition:
    """Assign sensors to robots and integrate each cell's mass and centroid.

    Args:
        sensors: Sensor positions q_j. Shape (m, 2) [m].
        readings: Sensor readings phi(q_j). Shape (m,) [density].
        robots: Robot positions p_i. Shape (n, 2) [m].
        cell_area: Area each sensor stands for, Delta A = arena area / m [m^2].
        assignment: A precomputed assignment (shape (m,)); computed if None.

    Returns:
        The partition.
    """
    n = len(robots)
    if assignment is None:
        assignment = nearest_robot(sensors, robots)
    mass = np.bincount(assignment, weights=readings, minlength=n)
    mx = np.bincount(assignment, weights=readings * sensors[:, 0], minlength=n)
    my = np.bincount(assignment, weights=readings * sensors[:, 1], minlength=n)
    centroids = robots.astype(float).copy()
    # An empty or all-zero cell has no centroid (0/0 in eq. 7): its robot keeps its own
    # position as target, so it holds still until its cell gains mass.
    has_mass = mass > 0.0
    centroids[has_mass, 0] = mx[has_mass] / mass[has_mass]
    centroids[has_mass, 1] = my[has_mass] / mass[has_mass]
    return Partition(assignment=assignment, masses=mass * cell_area, centroids=centroids)


def _squared_distances(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    dx = a[:, None, 0] - b[None, :, 0]
    dy = a[:, None, 1] - b[None, :, 1]
    return dx * dx + dy * dy
