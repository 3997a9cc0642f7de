"""Power-diagram assignment of the sensors: sensor j goes to argmin_i |q_j - p_i|^2 - w_i.

With all weights equal this is the ordinary discrete Voronoi partition of eq. 3. Raising w_i
grows robot i's cell. Plain numpy and scipy.

Few robots are decided by a blocked brute force; many by a KD-tree and the lifting trick: with
W = max_i w_i, robot i lifted to (x_i, y_i, sqrt(W - w_i)) and sensor j to (x_j, y_j, 0) are at
squared distance |q_j - p_i|^2 + W - w_i, so the nearest lifted robot is the power-nearest one.
Sensors within rounding of a tie are re-decided by the brute force, so both paths agree exactly.

Sensors on a grid (a :class:`~masnet_mj.partition.raster.SensorGrid` passed in) are read off
the power diagram's ridges row by row instead (:mod:`~masnet_mj.partition.power_ridges`,
:func:`~masnet_mj.partition.raster.raster_nearest` with the KD-tree as its exact rule),
the same assignment at a fraction of the KD-tree's cost (docs/consensus.md); a diagram the
raster cannot trust falls back on the KD-tree.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from masnet_mj.accelerators import BRUTE_FORCE_MAX_ROBOTS
from masnet_mj.partition.power_ridges import power_ridges
from masnet_mj.partition.raster import SensorGrid, raster_nearest

# Lifted distances closer than this (relative) are re-decided by the brute force.
TIE_RTOL = 1e-9
# Sensors per block of the brute force: bounds the (block, n) scratch arrays.
_BLOCK = 8192


def power_costs(sensors: np.ndarray, robots: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """|q_j - p_i|^2 - w_i for every sensor and robot.

    Args:
        sensors: Shape (m, 2) [m].
        robots: Shape (n, 2) [m].
        weights: w_i. Shape (n,) [m^2].

    Returns:
        Shape (m, n) [m^2].
    """
    dx = sensors[:, None, 0] - robots[None, :, 0]
    dy = sensors[:, None, 1] - robots[None, :, 1]
    return dx * dx + dy * dy - weights[None, :]


def power_assignment_brute_force(
    sensors: np.ndarray, robots: np.ndarray, weights: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Reference rule: argmin of the power cost, lowest robot index on ties, in blocks.

    Args:
        sensors: Shape (m, 2) [m].
        robots: Shape (n, 2) [m].
        weights: Shape (n,) [m^2].

    Returns:
        Robot index per sensor (shape (m,) int) and its power cost (shape (m,) [m^2]).
    """
    assignment = np.empty(len(sensors), dtype=np.intp)
    cost = np.empty(len(sensors))
    for start in range(0, len(sensors), _BLOCK):
        block = slice(start, start + _BLOCK)
        c = power_costs(sensors[block], robots, weights)
        assignment[block] = np.argmin(c, axis=1)  # the first minimum: lowest index wins ties
        cost[block] = c[np.arange(len(c)), assignment[block]]
    return assignment, cost


def power_assignment(
    sensors: np.ndarray,
    robots: np.ndarray,
    weights: np.ndarray,
    grid: SensorGrid | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Each sensor's power-nearest robot (equals :func:`power_assignment_brute_force`).

    Args:
        sensors: Shape (m, 2) [m].
        robots: Shape (n, 2) [m].
        weights: Shape (n,) [m^2].
        grid: The grid the sensors lie on (``SensorGrid.of(sensors)``), or None.

    Returns:
        Robot index per sensor (shape (m,) int) and its power cost (shape (m,) [m^2]).
    """
    sensors = np.asarray(sensors, dtype=float)
    robots = np.asarray(robots, dtype=float)
    weights = np.asarray(weights, dtype=float)
    if len(robots) <= BRUTE_FORCE_MAX_ROBOTS or len(sensors) == 0:
        return power_assignment_brute_force(sensors, robots, weights)
    if grid is not None:
        rastered = _raster_assignment(grid, robots, weights)
        if rastered is not None:  # its cost as the brute force rounds it, to the bit
            assignment = rastered[0]
            # dx^2 + dy^2 - w in place, gathering with take (half the time of fancy indexing).
            x, y = np.ascontiguousarray(robots.T)  # take is slow from a strided view
            dx = sensors[:, 0] - x.take(assignment)
            dy = sensors[:, 1] - y.take(assignment)
            dx *= dx
            dy *= dy
            dx += dy
            dx -= weights.take(assignment)
            return assignment, dx
    top = weights.max()
    lifted = np.column_stack([robots, np.sqrt(top - weights)])
    flat = np.column_stack([sensors, np.zeros(len(sensors))])
    dist, idx = cKDTree(lifted).query(flat, k=2)
    assignment = idx[:, 0].astype(np.intp)
    cost = dist[:, 0] ** 2 - top
    near_tie = dist[:, 1] - dist[:, 0] <= TIE_RTOL * (1.0 + dist[:, 1])
    if np.any(near_tie):
        assignment[near_tie], cost[near_tie] = power_assignment_brute_force(
            sensors[near_tie], robots, weights
        )
    return assignment, cost


def _raster_assignment(
    grid: SensorGrid, robots: np.ndarray, weights: np.ndarray
) -> tuple[np.ndarray, int] | None:
    """The power assignment read off the diagram's ridges and how many sensors the exact rule
    decided (:func:`~masnet_mj.partition.raster.raster_nearest`), or None where the raster cannot
    trust the diagram (qhull fails, :func:`power_ridges` finds it unsound, or two generators
    of a ridge are so close that rounding in the power costs could outweigh a sensor's
    distance ``tolerance`` from their ridge)."""
    reach, tolerance = grid.reach(), grid.tolerance()
    try:
        diagram = power_ridges(robots, weights, reach)
    except ValueError:
        return None
    if not diagram.sound:
        return None
    # A sensor tolerance from the ridge of a and b has powers 2 |p_a - p_b| tolerance apart;
    # the brute force's costs are rounded within ~1e-15 of their size (|q - p|^2 and |w|).
    a, b = robots[diagram.pairs[:, 0]], robots[diagram.pairs[:, 1]]
    scale = reach**2 + float(np.abs(weights).max())
    if len(a) and 2.0 * np.hypot(*(a - b).T).min() * tolerance <= 1e-12 * scale:
        return None

    def exact(sx: np.ndarray, sy: np.ndarray) -> np.ndarray:
        # The lifted KD-tree (no grid): the brute force's assignment, for a few thousand
        # sensors in ~2 ms at 1000 robots where the brute force takes ~30.
        return power_assignment(np.column_stack([sx, sy]), robots, weights)[0]

    return raster_nearest(grid, robots, diagram.pairs, diagram.ends, tolerance, exact)
