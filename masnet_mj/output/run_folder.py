"""A run's folder, streamed while the run goes.

It holds ``metrics.csv`` (one row per tick), ``trajectories.npz`` (see
:mod:`~masnet_mj.output.trajectories`), ``scenario.toml`` (the resolved scenario: every key,
overrides applied; ``masnet-mj run DIR/scenario.toml`` runs it again) and ``summary.json``
(with a ``provenance`` entry: version, git commit, overrides).

While the run goes, its rows are appended to ``metrics.partial.csv`` and flushed at least
every :data:`FLUSH_SECONDS` of wall time, so a run killed outright (SIGKILL, a power cut) leaves its
rows up to the last flush in a file that says it is partial; the series themselves spill to
``.series.partial.f64`` so memory stays bounded. At the end the files are written
atomically, ``summary.json`` last, and the partial files removed. A previous run's
``summary.json`` is removed before anything else, so a folder that holds a ``summary.json``
holds the ``metrics.csv`` of the same run.
"""

from __future__ import annotations

import math
import os
import time
from pathlib import Path
from typing import IO, Any

from masnet_mj.output.files import csv_cell, json_text, write_atomic
from masnet_mj.output.paths import inside
from masnet_mj.output.trajectories import TrajectoryWriter
from masnet_mj.result import RunResult
from masnet_mj.scenario.writer import scenario_toml
from masnet_mj.tick import RunInfo, TickState

#: A run's result files, in the order a new run removes them (the summary first).
RESULT_FILES = ("summary.json", "metrics.csv", "scenario.toml", "trajectories.npz")
#: Longest wall time between two flushes of the partial rows [s].
FLUSH_SECONDS = 2.0


def csv_header(n_robots: int) -> list[str]:
    """The columns of ``metrics.csv``."""
    return (
        ["t", "h1", "h2", "mean_centroid_distance"]
        + [f"workload_{i:02d}" for i in range(n_robots)]
        + ["min_pair_distance", "robot_contacts", "encroaching"]
    )


def csv_row(values: list[Any]) -> str:
    """One line of ``metrics.csv``."""
    return ",".join(csv_cell(v) for v in values) + "\n"


def _state_row(state: TickState) -> list[Any]:
    return [
        float(state.time),
        float(state.h1),
        float(state.h2),
        float(state.mean_centroid_distance),
        *(float(w) for w in state.partition.masses),
        float(state.min_pair_distance),
        int(state.robot_contacts),
        state.encroaching,
    ]


def write_metrics(result: RunResult, handle: IO[str]) -> None:
    """The whole ``metrics.csv`` of a result, row by row."""
    handle.write(",".join(csv_header(result.workloads.shape[1])) + "\n")
    extra = list(result.series.values())
    for k in range(len(result.times)):
        values: list[Any] = [
            float(result.times[k]),
            float(result.h1[k]),
            float(result.h2[k]),
            float(result.mean_centroid_distance[k]),
            *(float(w) for w in result.workloads[k]),
            *(column[k].item() for column in extra),
        ]
        handle.write(csv_row(values))


class RunFolder:
    """The folder of one run: begun before the run, streamed during it, finished after.

    Args:
        path: The folder (created by :meth:`begin`).
    """

    def __init__(self, path: Path, provenance: dict[str, Any] | None = None) -> None:
        self.path = path
        self.provenance = provenance
        self._trajectories: TrajectoryWriter | None = None
        self._partial: IO[str] | None = None
        self._pending: list[str] = []
        self._extra: list[str] = []
        self._rows = 0
        self._n_robots = 0
        self._flushed = 0.0

    @property
    def spill(self) -> Path:
        """Where the run's series spill (see :class:`~masnet_mj.series.SeriesAccumulator`)."""
        return inside(self.path / ".series.partial.f64", self.path)

    @property
    def partial(self) -> Path:
        return inside(self.path / "metrics.partial.csv", self.path)

    def begin(self, info: RunInfo) -> None:
        """Create the folder, drop a previous run's files, open the partial rows."""
        self.path.mkdir(parents=True, exist_ok=True)
        for name in RESULT_FILES:  # the summary first: see the module doc
            inside(self.path / name, self.path).unlink(missing_ok=True)
        self._n_robots = info.n_robots
        self._trajectories = TrajectoryWriter(self.path, info)
        self._partial = open(self.partial, "w", encoding="utf-8", newline="")
        self._rows = 0
        self._flushed = time.monotonic()

    def __call__(self, state: TickState) -> None:
        """Observe one tick: append its row, flushing every FLUSH_SECONDS."""
        if self._partial is None:
            return
        if self._trajectories is not None:
            self._trajectories(state)
        if self._rows == 0:
            # The field model's own figures (gas remaining, ...) are further columns, named
            # on the first row.
            self._extra = sorted(state.extra)
            self._pending.append(",".join(csv_header(self._n_robots) + self._extra) + "\n")
        row = _state_row(state) + [float(state.extra.get(k, math.nan)) for k in self._extra]
        self._pending.append(csv_row(row))
        self._rows += 1
        if time.monotonic() - self._flushed >= FLUSH_SECONDS:
            self._flush()

    def _flush(self) -> None:
        # Whole lines only: a kill between two flushes loses rows, never leaves half of one.
        assert self._partial is not None
        self._partial.write("".join(self._pending))
        self._partial.flush()
        self._pending.clear()
        self._flushed = time.monotonic()

    def finish(self, result: RunResult) -> dict[str, Any]:
        """Write ``metrics.csv`` then ``summary.json``; remove the partial files.

        Raises:
            OSError: If a file cannot be written (a full disk); the partial files then stay.
        """
        if self._partial is not None:
            self._flush()
            self._partial.close()
            self._partial = None
        summary = result.summary()
        if self.provenance is not None:
            summary["provenance"] = self.provenance
        metrics = inside(self.path / "metrics.csv", self.path)
        if self._rows and self._rows == len(result.times):
            # The streamed rows are the result's rows, complete: the partial file becomes
            # metrics.csv in one rename.
            os.replace(self.partial, metrics)
        else:  # rows the stream did not see (a run stopped before its first tick)
            write_atomic(metrics, lambda h: write_metrics(result, h))
        if self._trajectories is not None:
            self._trajectories.finish()
        header = "The resolved scenario of this run: masnet-mj run it to reproduce the run."
        write_atomic(
            inside(self.path / "scenario.toml", self.path), scenario_toml(result.scenario, header)
        )
        write_atomic(inside(self.path / "summary.json", self.path), json_text(summary))
        self.partial.unlink(missing_ok=True)
        self.spill.unlink(missing_ok=True)
        return summary


def write_run(
    result: RunResult, out_dir: Path, provenance: dict[str, Any] | None = None
) -> dict[str, Any]:
    """Write the files of a run that was not streamed (no trajectories); return the summary."""
    folder = RunFolder(out_dir, provenance)
    out_dir.mkdir(parents=True, exist_ok=True)
    return folder.finish(result)
