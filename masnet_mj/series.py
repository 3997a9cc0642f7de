"""The per-tick series of a run, gathered by one accumulator, in memory or spilled to disk."""

from __future__ import annotations

import contextlib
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
    memory map, so a run of any length holds one block in memory. A spill that fails (a full
    disk) moves the rows back into memory and goes on there: the run still ends with its
    result.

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
        self._spilled = 0  # rows in the spill file, flushed
        self._file: BinaryIO | None = None
        self._table: np.ndarray | None = None
        if spill is not None:
            try:
                self._file = open(spill, "wb")
            except OSError:
                self._to_memory()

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
        try:
            self._file.write(self._block[: self._in_block].tobytes())
            self._file.flush()
        except OSError:
            self._to_memory()
            return
        self._spilled += self._in_block
        self._in_block = 0

    def _to_memory(self) -> None:
        """Read the flushed rows back and keep every row in memory from now on."""
        spilled = np.zeros((0, self.width))
        if self._file is not None:
            with contextlib.suppress(OSError):
                self._file.close()  # what it still buffers is in the block too
            self._file = None
        if self._spill is not None and self._spilled:
            spilled = np.fromfile(self._spill, dtype=np.float64, count=self._spilled * self.width)
            spilled = spilled.reshape(self._spilled, self.width)
        if self._spill is not None:
            with contextlib.suppress(OSError):
                self._spill.unlink(missing_ok=True)
        self._block = np.concatenate([spilled, self._block[: self._in_block], self._block])
        self._in_block, self._spill = self._rows, None

    def table(self) -> np.ndarray:
        """Every row so far. Shape (T, len(SCALARS) + n); read-only when spilled."""
        if self._table is None:
            if self._spill is None:
                self._table = self._block[: self._rows]
            elif self._file is not None and self._in_block:
                self._write_block()
                return self.table()  # spilled, or back in memory if the disk was full
            else:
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
            self.table()  # back in memory, with no file, if the last block did not fit
        if self._file is not None:
            self._file.close()
            self._file = None
