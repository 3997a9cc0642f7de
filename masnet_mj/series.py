"""The per-tick series of a run, gathered by one accumulator, in memory or spilled to disk."""

from __future__ import annotations

from pathlib import Path
from typing import BinaryIO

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
    """One row per observed tick: the scalars of :data:`SCALARS`, then the workloads M_i.

    In memory, storage grows by doubling (O(1) per row, no Python list per column). With a
    ``spill`` file, rows are appended to it in blocks of ``block_rows`` and read back through a
    memory map, so a run of any length holds one block in memory.

    Args:
        n_robots: Workload columns per row.
        spill: A file for the rows (float64, row-major), or None to keep them in memory.
        block_rows: Rows held in memory before they are appended to ``spill``.
    """

    def __init__(self, n_robots: int, spill: Path | None = None, block_rows: int = 4096) -> None:
        self.width = len(SCALARS) + n_robots
        self._block = np.zeros((block_rows if spill else 1024, self.width))
        self._in_block = 0
        self._rows = 0
        self._spill = spill
        self._file: BinaryIO | None = open(spill, "wb") if spill else None
        self._table: np.ndarray | None = None

    def __len__(self) -> int:
        return self._rows

    def add(self, state: TickState) -> None:
        """Append the row of one tick."""
        if self._in_block == len(self._block):
            if self._file is not None:
                self._write_block()
            else:
                self._block = np.concatenate([self._block, np.zeros_like(self._block)])
        self._fill(self._block[self._in_block], state)
        self._in_block += 1
        self._rows += 1
        self._table = None

    def replace_last(self, state: TickState) -> None:
        """Write the last row again from ``state`` (the same tick, decided otherwise)."""
        # A block is written out only when the next row needs its room: the last row is in
        # the current block whenever there is one.
        assert self._in_block > 0
        self._fill(self._block[self._in_block - 1], state)
        self._table = None

    @staticmethod
    def _fill(row: np.ndarray, state: TickState) -> None:
        row[: len(SCALARS)] = (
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
        row[len(SCALARS) :] = state.partition.masses

    def _write_block(self) -> None:
        assert self._file is not None
        self._file.write(self._block[: self._in_block].tobytes())
        self._in_block = 0

    def table(self) -> np.ndarray:
        """Every row so far. Shape (T, len(SCALARS) + n); read-only when spilled."""
        if self._table is None:
            if self._spill is None:
                self._table = self._block[: self._rows]
            else:
                if self._file is not None:
                    self._write_block()
                    self._file.flush()
                self._table = (
                    np.memmap(
                        self._spill, dtype=np.float64, mode="r", shape=(self._rows, self.width)
                    )
                    if self._rows
                    else np.zeros((0, self.width))
                )
        return self._table

    def column(self, name: str) -> np.ndarray:
        """One scalar column. Shape (T,)."""
        return self.table()[:, SCALARS.index(name)]

    def workloads(self) -> np.ndarray:
        """Workloads per row. Shape (T, n)."""
        return self.table()[:, len(SCALARS) :]

    def close(self) -> None:
        """Close the spill file (its rows stay readable through :meth:`table` until deleted)."""
        if self._file is not None:
            self.table()
            self._file.close()
            self._file = None
