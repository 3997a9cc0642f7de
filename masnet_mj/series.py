"""The per-tick series of a run, gathered by one accumulator."""

from __future__ import annotations

import numpy as np

from masnet_mj.tick import TickState

#: The scalar columns, in ``metrics.csv`` order after the workloads.
SCALARS = (
    "time",
    "h1",
    "h2",
    "mean_centroid_distance",
    "min_pair_distance",
    "robot_contacts",
    "encroaching",
    "safety_solve_ms",
    "safety_failed",
)


class SeriesAccumulator:
    """One row per observed tick: the scalars of :data:`SCALARS` and the workloads M_i.

    Storage grows by doubling, so a row costs O(1) amortised and no Python list per column.

    Args:
        n_robots: Workload columns per row.
    """

    def __init__(self, n_robots: int, capacity: int = 1024) -> None:
        self._scalars = np.zeros((capacity, len(SCALARS)))
        self._workloads = np.zeros((capacity, n_robots))
        self._rows = 0

    def __len__(self) -> int:
        return self._rows

    def add(self, state: TickState) -> None:
        """Append the row of one tick."""
        if self._rows == len(self._scalars):
            self._scalars = np.concatenate([self._scalars, np.zeros_like(self._scalars)])
            self._workloads = np.concatenate([self._workloads, np.zeros_like(self._workloads)])
        row = self._rows
        self._scalars[row] = (
            state.time,
            state.h1,
            state.h2,
            state.mean_centroid_distance,
            state.min_pair_distance,
            state.robot_contacts,
            state.encroaching,
            state.reference.solve_ms,
            state.reference.failed,
        )
        self._workloads[row] = state.partition.masses
        self._rows += 1

    def column(self, name: str) -> np.ndarray:
        """One scalar column. Shape (T,)."""
        return self._scalars[: self._rows, SCALARS.index(name)].copy()

    def workloads(self) -> np.ndarray:
        """Workloads per row. Shape (T, n)."""
        return self._workloads[: self._rows].copy()
