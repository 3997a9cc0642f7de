"""Reading result folders for plots: a run (``summary.json``), a sweep (``runs.csv``), or a
reproduction (``masnet-mj reproduce``'s ``runs/<variant>__seed<NNNN>/``).

A run folder is what ``masnet-mj run`` writes (see :mod:`masnet_mj.output.run_folder`); a
sweep folder holds ``runs.csv`` (one row per run), ``aggregate.csv`` and optionally
``paired.csv``, with the runs themselves under ``runs/``.
"""

from __future__ import annotations

import csv
import json
import math
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np

from masnet_mj.exceptions import FolderError


def folder_kind(path: Path) -> str:
    """``"sweep"`` if ``path`` holds ``runs.csv``, ``"run"`` if it holds ``summary.json``,
    ``"study"`` if it holds the runs of a reproduction (``runs/<variant>__seed<NNNN>/``).

    Raises:
        FolderError: ``PATH: neither a run folder (summary.json), a sweep folder (runs.csv)
            nor a reproduction folder (runs/<variant>__seed<NNNN>/)``.
    """
    if (path / "runs.csv").is_file():
        return "sweep"
    if (path / "summary.json").is_file():
        return "run"
    if any((path / "runs").glob("*__seed*/summary.json")):
        return "study"
    raise FolderError(
        f"{path}: neither a run folder (summary.json), a sweep folder (runs.csv) nor a "
        "reproduction folder (runs/<variant>__seed<NNNN>/)"
    )


def read_metrics(path: Path) -> dict[str, np.ndarray]:
    """``metrics.csv`` as one float array per column; an empty cell (non-finite) reads NaN."""
    with open(path, newline="") as handle:
        rows = list(csv.reader(handle))
    if not rows:
        raise FolderError(f"{path}: empty")
    header, body = rows[0], rows[1:]
    values = np.array(
        [[float(cell) if cell else math.nan for cell in row] for row in body], dtype=float
    ).reshape(len(body), len(header))
    return {name: values[:, k] for k, name in enumerate(header)}


def read_table(path: Path) -> list[dict[str, Any]]:
    """A CSV table as dicts; numeric cells become floats, empty cells NaN, the rest stay text."""
    with open(path, newline="") as handle:
        return [{key: _cell(value) for key, value in row.items()} for row in csv.DictReader(handle)]


def _cell(value: str | None) -> Any:
    if value is None or value == "":
        return math.nan
    try:
        return float(value)
    except ValueError:
        return value


@dataclass(frozen=True)
class RunData:
    """One run folder, its files read on first use.

    Attributes:
        path: The folder.
    """

    path: Path

    @cached_property
    def summary(self) -> dict[str, Any]:
        """``summary.json``."""
        result: dict[str, Any] = json.loads((self.path / "summary.json").read_text())
        return result

    @cached_property
    def metrics(self) -> dict[str, np.ndarray]:
        """``metrics.csv``, one array per column, shape (T,)."""
        return read_metrics(self.path / "metrics.csv")

    @cached_property
    def trajectories(self) -> dict[str, np.ndarray]:
        """``trajectories.npz`` (see :mod:`masnet_mj.output.trajectories`)."""
        with np.load(self.path / "trajectories.npz", allow_pickle=False) as archive:
            return {name: archive[name] for name in archive.files}

    @cached_property
    def scenario(self) -> Any:
        """The resolved :class:`~masnet_mj.scenario.Scenario` of ``scenario.toml``."""
        from masnet_mj.scenario import load_scenario

        return load_scenario(self.path / "scenario.toml")

    @property
    def label(self) -> str:
        """``scenario (seed N)``, for legends."""
        return f"{self.summary['scenario']} (seed {self.summary['seed']})"

    def workloads(self) -> np.ndarray:
        """Each robot's workload per tick. Shape (T, n) [density · m^2]."""
        names = sorted(k for k in self.metrics if k.startswith("workload_"))
        return np.stack([self.metrics[k] for k in names], axis=1)


@dataclass(frozen=True)
class SweepData:
    """One sweep folder: ``runs.csv``, and ``paired.csv`` when the sweep had a baseline.

    Attributes:
        path: The folder.
    """

    path: Path

    @cached_property
    def runs(self) -> list[dict[str, Any]]:
        """The rows of ``runs.csv``."""
        return read_table(self.path / "runs.csv")

    @cached_property
    def paired(self) -> list[dict[str, Any]]:
        """The rows of ``paired.csv`` (empty without a baseline)."""
        path = self.path / "paired.csv"
        return read_table(path) if path.is_file() else []

    @cached_property
    def spec(self) -> dict[str, Any]:
        """``sweep.json`` (empty if absent)."""
        path = self.path / "sweep.json"
        spec: dict[str, Any] = json.loads(path.read_text()) if path.is_file() else {}
        return spec

    def grid_keys(self) -> list[str]:
        """The grid's dotted keys: the columns of ``runs.csv`` between ``scenario`` and ``seed``."""
        columns = list(self.runs[0]) if self.runs else []
        if "scenario" not in columns or "seed" not in columns:
            return []
        return columns[columns.index("scenario") + 1 : columns.index("seed")]


__all__ = ["RunData", "SweepData", "folder_kind", "read_metrics", "read_table"]
