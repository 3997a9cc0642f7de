"""A grid of regions over the sensors, so that a robot's step spends only nearby budgets.

Used by :class:`~masnet_mj.partition.PartitionTracker`: a region's budget grows by twice the
largest step near it (:meth:`Regions.spread`), a lone region's by the sum of the two largest
steps (:func:`two_largest_sum`). Plain numpy.
"""

from __future__ import annotations

import numpy as np

from masnet_mj.accelerators import FEW_ROBOTS


class Regions:
    """A grid of regions over the sensors, for budgets that a far robot does not spend.

    About 2 x 2 cells' worth of robots per region (side ~ 2 / sqrt(n) on the unit square); fewer
    than 3 x 3 regions is no gain, and then there is one.

    Args:
        sensors: Shape (m, 2) [m].
        n: Number of robots.
    """

    def __init__(self, sensors: np.ndarray, n: int) -> None:
        side = int(np.sqrt(n) / 2)
        self.side = side if side >= 3 and len(sensors) else 1
        self.count = self.side**2
        self.lo = sensors.min(axis=0) if len(sensors) else np.zeros(2)
        extent = sensors.max(axis=0) - self.lo if len(sensors) else np.ones(2)
        self.size = np.maximum(extent, 1e-300) / self.side
        # A robot two regions away or more (Chebyshev) is at least one region's side away from
        # every sensor of the region; shaved so that rounding at a region's edge cannot matter.
        self.reach = float(self.size.min()) * (1.0 - 1e-9) if self.count > 1 else np.inf
        self.of_sensor = self.of(sensors) if self.count > 1 else np.zeros(len(sensors), np.intp)

    def of(self, points: np.ndarray) -> np.ndarray:
        """Flat region index of each point, points outside taken to the nearest region."""
        cell = np.floor((points - self.lo) / self.size).astype(np.intp)
        np.clip(cell, 0, self.side - 1, out=cell)
        return cell[:, 0] * self.side + cell[:, 1]

    def spread(self, moves: np.ndarray, before: np.ndarray, after: np.ndarray) -> np.ndarray:
        """Largest step of a robot in or next to each region, before or after the step.

        Args:
            moves: Each robot's step [m]. Shape (n,).
            before: Its region before the step. Shape (n,) int.
            after: Its region after. Shape (n,) int.

        Returns:
            Shape (count,) [m].
        """
        largest = np.zeros(self.count)
        np.maximum.at(largest, before, moves)
        np.maximum.at(largest, after, moves)
        # The largest over each region's 3 x 3 block (outside the grid counts as 0, as steps
        # are >= 0): a separable maximum over shifted views, the same values as scipy's
        # maximum_filter(size=3, mode="constant") at a fraction of its call overhead.
        side = self.side
        padded = np.zeros((side + 2, side + 2))
        padded[1:-1, 1:-1] = largest.reshape(side, side)
        rows = np.maximum(np.maximum(padded[:-2], padded[1:-1]), padded[2:])
        near = np.maximum(np.maximum(rows[:, :-2], rows[:, 1:-1]), rows[:, 2:])
        return near.ravel()


def two_largest_sum(values: np.ndarray) -> float:
    """The sum of the two largest values (of all, if fewer than two). Shape (n,) [m]."""
    if len(values) < 2:
        return float(values.sum())
    if len(values) <= FEW_ROBOTS:
        return two_largest_sum_py(values.tolist())
    return float(np.partition(values, -2)[-2:].sum())


def two_largest_sum_py(values: list[float]) -> float:
    """:func:`two_largest_sum` of a list of Python floats, as it sums them."""
    if len(values) < 2:
        return float(np.sum(values))
    first, second = sorted(values)[-2:]
    return first + second
