"""The stateless partition: cells of the sensors (eq. 3), masses (eq. 4), centroids (eq. 7).

Each sensor reports to its nearest robot; the groups of sensors are the discrete Voronoi cells.
No cell boundary is ever computed (paper section 2.2). Plain numpy.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from masnet_mj.partition.nearest import nearest_robot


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
    centroids = centroids_from_moments(mass, np.column_stack([mx, my]), robots)
    return Partition(assignment=assignment, masses=mass * cell_area, centroids=centroids)


def centroids_from_moments(
    masses: np.ndarray,
    moments: np.ndarray,
    robots: np.ndarray,
    origin: np.ndarray | None = None,
) -> np.ndarray:
    """Each cell's centroid, first moment over mass (eq. 7); the robot's position if massless.

    Args:
        masses: Each cell's integral of the density, in any unit of area. Shape (n,).
        moments: Each cell's first moments, integrals of the density times x and times y, in
            the same unit of area and with coordinates from ``origin``. Shape (n, 2).
        robots: Robot positions p_i. Shape (n, 2) [m].
        origin: Origin of the moments' coordinates; the arena's if None. Shape (2,) [m].

    Returns:
        Centroids, a new array. Shape (n, 2) [m].
    """
    has_mass = masses > 0.0
    if np.logical_and.reduce(has_mass):  # has_mass.all(), without its Python wrapper
        # Every cell has mass (most ticks): the same divisions and additions as below, on
        # whole arrays rather than through boolean indices.
        centroids = moments / masses[:, None]
        if origin is not None:
            centroids += origin
        return centroids
    centroids = np.array(robots, dtype=float)
    # An empty or all-zero cell has no centroid (0/0 in eq. 7): its robot keeps its own
    # position as target, so it holds still until its cell gains mass.
    centroids[has_mass] = moments[has_mass] / masses[has_mass, None]
    if origin is not None:
        centroids[has_mass] += origin
    return centroids
