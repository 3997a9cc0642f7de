"""A run's folder, written as a transaction while the run goes.

It holds ``metrics.csv`` (one row per tick), ``trajectories.npz`` (see
:mod:`~masnet_mj.output.trajectories`), ``scenario.toml`` (the resolved scenario: every key,
overrides applied; ``masnet-mj run DIR/scenario.toml`` runs it again) and ``summary.json``
(with a ``provenance`` entry: version, git commit, overrides).

The folder is locked for the whole run and everything is written into its staging folder
(:mod:`~masnet_mj.output.transaction`): a second writer is refused, and the previous run's
files stay as they were until the new run's are complete and moved into place, an
interrupted run's likewise (``"status": "interrupted"``). While the run goes, its rows are
appended to ``STAGING/metrics.partial.csv`` and flushed at least every :data:`FLUSH_SECONDS`
of wall time, so a run killed outright (SIGKILL, a power cut) leaves its rows up to the last
flush there until the next run of the folder cleans it; the series spill to
``STAGING/.series.partial.f64`` so memory stays bounded.

A write that fails (a full disk, a read-only or failing file system) stops the folder's
writing, not the run: :meth:`RunFolder.finish` then raises :class:`OutputError` with one line,
and the caller still has the result to print.
"""

from __future__ import annotations

import contextlib
import math
import os
import time
import tomllib
from pathlib import Path
from typing import IO, Any

from masnet_mj.exceptions import OutputError
from masnet_mj.output.earlier import EarlierRun, earlier_run
from masnet_mj.output.files import csv_cell, json_text, write_atomic, write_error
from masnet_mj.output.paths import inside, same_file
from masnet_mj.output.trajectories import TrajectoryWriter
from masnet_mj.output.transaction import Transaction
from masnet_mj.result import RunResult
from masnet_mj.scenario.config import Scenario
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
    """The folder of one run: locked and staged, streamed during the run, committed after.

    Args:
        path: The folder (created by :meth:`open`).
        provenance: The ``provenance`` entry of ``summary.json``.
        flag: The option that named the folder, for messages.
    """

    def __init__(
        self, path: Path, provenance: dict[str, Any] | None = None, flag: str = "--out"
    ) -> None:
        self.path = path
        self.provenance = provenance
        self.flag = flag
        self.transaction = Transaction(path, flag, RESULT_FILES)
        #: Why writing stopped (one line), or None.
        self.failure: str | None = None
        #: The files the commit put into the folder, and those it kept (a rerun's scenario).
        self.written: list[str] = []
        self.kept: list[str] = []
        #: The earlier run the commit replaced, or None.
        self.replaced: EarlierRun | None = None
        self._trajectories: TrajectoryWriter | None = None
        self._partial: IO[str] | None = None
        self._pending: list[str] = []
        self._extra: list[str] = []
        self._rows = 0
        self._n_robots = 0
        self._flushed = 0.0

    @property
    def staging(self) -> Path:
        """Where the run's files are written until the commit."""
        return self.transaction.staging

    @property
    def spill(self) -> Path:
        """Where the run's series spill (see :class:`~masnet_mj.series.SeriesAccumulator`)."""
        return inside(self.staging / ".series.partial.f64", self.path)

    @property
    def partial(self) -> Path:
        return inside(self.staging / "metrics.partial.csv", self.path)

    def open(self) -> None:
        """Take the folder's lock and a fresh staging folder (before any run time is spent).

        Raises:
            OutputError: Another process is writing the folder, or it cannot be written.
        """
        if not self.transaction.held:
            self.transaction.open()

    def begin(self, info: RunInfo) -> None:
        """Open the staged files (taking the lock first if :meth:`open` was not called)."""
        self.open()
        self._n_robots = info.n_robots
        self._rows = 0
        self._flushed = time.monotonic()
        try:
            self._trajectories = TrajectoryWriter(self.staging, info)
            self._partial = open(self.partial, "w", encoding="utf-8", newline="")
        except OSError as exc:
            self._fail(exc)

    def __call__(self, state: TickState) -> None:
        """Observe one tick: append its row, flushing every FLUSH_SECONDS."""
        if self._partial is None:
            return
        try:
            if self._trajectories is not None:
                self._trajectories(state)
            if self._rows == 0:
                # The field model's own figures (gas remaining, ...) are further columns,
                # named on the first row.
                self._extra = sorted(state.extra)
                header = csv_header(self._n_robots) + self._extra
                self._pending.append(",".join(header) + "\n")
            row = _state_row(state) + [float(state.extra.get(k, math.nan)) for k in self._extra]
            self._pending.append(csv_row(row))
            self._rows += 1
            if time.monotonic() - self._flushed >= FLUSH_SECONDS:
                self._flush()
        except OSError as exc:
            self._fail(exc)

    def _fail(self, exc: OSError) -> None:
        """Stop writing (the run goes on): remember why, free what was staged."""
        self.failure = write_error(exc, f"{self.flag} {self.path}")
        for handle in (self._partial,):
            if handle is not None:
                with contextlib.suppress(OSError):
                    handle.close()
        self._partial = None
        if self._trajectories is not None:
            with contextlib.suppress(OSError):
                self._trajectories.discard()
            self._trajectories = None
        self._pending.clear()

    def _flush(self) -> None:
        # Whole lines only: a kill between two flushes loses rows, never leaves half of one.
        assert self._partial is not None
        self._partial.write("".join(self._pending))
        self._partial.flush()
        self._pending.clear()
        self._flushed = time.monotonic()

    def finish(self, result: RunResult) -> dict[str, Any]:
        """Stage ``metrics.csv``, ``trajectories.npz``, ``scenario.toml``, ``summary.json``
        and commit them; the lock is released.

        A scenario run from this folder's own ``scenario.toml`` keeps that file as it is (the
        caller checked that the run's resolved scenario is the same).

        Raises:
            OutputError: A file cannot be written (one line); the previous run's files stay.
        """
        try:
            if self.failure is None:
                return self._commit(result)
        except OSError as exc:
            self.failure = write_error(exc, f"{self.flag} {self.path}")
        finally:
            self.release()
        raise OutputError(self.failure)

    def _commit(self, result: RunResult) -> dict[str, Any]:
        self.open()  # write_run: nothing was streamed
        summary = result.summary()
        if self.provenance is not None:
            summary["provenance"] = self.provenance
        names = ["metrics.csv", "summary.json"]
        metrics = inside(self.staging / "metrics.csv", self.path)
        if self._partial is not None:
            self._flush()
            self._partial.close()
            self._partial = None
        if self._rows and self._rows == len(result.times):
            # The streamed rows are the result's rows, complete: the partial file becomes
            # metrics.csv in one rename.
            os.replace(self.partial, metrics)
        else:  # rows the stream did not see (a run stopped before its first tick)
            write_atomic(metrics, lambda h: write_metrics(result, h))
        if self._trajectories is not None:
            self._trajectories.finish()
            self._trajectories = None
            names.append("trajectories.npz")
        kept = same_file(Path(result.scenario.path), self.path / "scenario.toml")
        if not kept:
            header = "The resolved scenario of this run: masnet-mj run it to reproduce the run."
            write_atomic(self.staging / "scenario.toml", scenario_toml(result.scenario, header))
            names.append("scenario.toml")
        write_atomic(self.staging / "summary.json", json_text(summary))
        self.partial.unlink(missing_ok=True)
        self.spill.unlink(missing_ok=True)
        self.transaction.results = tuple(
            name for name in RESULT_FILES if not (kept and name == "scenario.toml")
        )
        self.replaced = earlier_run(self.path, result.scenario)
        self.transaction.commit(names)
        self.written = sorted(names, key=RESULT_FILES.index)
        self.kept = ["scenario.toml"] if kept else []
        return summary

    def release(self) -> None:
        """Close the staged files, drop them if uncommitted, let another writer in."""
        if self._partial is not None:
            with contextlib.suppress(OSError):
                self._partial.close()
            self._partial = None
        if self._trajectories is not None:
            with contextlib.suppress(OSError):
                self._trajectories.discard()
            self._trajectories = None
        self.transaction.release()


def ran(result: RunResult) -> bool:
    """Whether ``result`` is worth a folder: not a run stopped before its first step.

    Such a run (a stop signal as it started, or a sweep's task that started after the sweep
    was stopped) would replace a folder's previous run with one row of tick 0.
    """
    return result.status != "interrupted" or len(result.times) > 1


def check_rerun(scenario: Scenario, folder: Path) -> None:
    """A scenario run from ``folder/scenario.toml`` must be that file's scenario unchanged.

    The run keeps the file as it is (it is the run's input: ``masnet-mj run out/N/scenario.toml``
    reruns a run in its own folder); a ``--set``, ``--seed`` or ``--duration`` that changes it
    would have to rewrite it.

    Raises:
        OutputError: ``--out DIR: holds the scenario file being run ...``.
    """
    own = folder / "scenario.toml"
    if not same_file(Path(scenario.path), own):
        return
    try:
        stored = tomllib.loads(own.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        stored = None
    if stored != tomllib.loads(scenario_toml(scenario)):
        raise OutputError(
            f"--out {folder}: holds the scenario file being run ({own}), which this run's "
            "overrides would rewrite; give another --out"
        )


def write_run(
    result: RunResult, out_dir: Path, provenance: dict[str, Any] | None = None
) -> dict[str, Any]:
    """Write the files of a run that was not streamed (no trajectories); return the summary."""
    return RunFolder(out_dir, provenance).finish(result)
