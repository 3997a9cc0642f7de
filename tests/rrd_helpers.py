"""Helpers of the recording tests: the command line, ``rerun rrd verify`` and a .rrd reader."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pyarrow as pa
from rerun.chunk import RrdReader

from masnet_mj import recording
from masnet_mj.scenario import Scenario, load_scenario

ROOT = Path(__file__).resolve().parent.parent
DYNAMIC = ROOT / "scenarios" / "paper-dynamic-consensus.toml"
MASNET = (sys.executable, "-m", "masnet_mj")


def masnet(*args: str, **kwargs) -> subprocess.CompletedProcess[str]:
    """Run the command line from this checkout (its package first on the path)."""
    return subprocess.run(
        [*MASNET, *args],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=300,
        **kwargs,
    )


def rrd_verify(path: Path) -> subprocess.CompletedProcess[str]:
    """``rerun rrd verify`` from the CLI that ships with rerun-sdk."""
    return subprocess.run(
        [sys.executable, "-m", "rerun_cli", "rrd", "verify", str(path)],
        capture_output=True,
        text=True,
        timeout=120,
    )


class Recording:
    """A .rrd read back with rerun.chunk.RrdReader: rows of each entity, sorted by tick."""

    def __init__(self, path: Path) -> None:
        self.static: dict[str, list[pa.RecordBatch]] = {}
        self.temporal: dict[str, list[pa.RecordBatch]] = {}
        for chunk in RrdReader(path).stream():
            table = self.static if chunk.is_static else self.temporal
            table.setdefault(chunk.entity_path, []).append(chunk.to_record_batch())

    @property
    def entities(self) -> set[str]:
        return set(self.static) | set(self.temporal)

    def columns(self, entity: str, *, static: bool) -> set[str]:
        """Names of the columns of entity's static (or temporal) chunks."""
        table = self.static if static else self.temporal
        return {name for batch in table.get(entity, []) for name in batch.schema.names}

    def rows(self, entity: str, component: str) -> tuple[np.ndarray, np.ndarray, list]:
        """(ticks, sim_time [ns], values) of the rows of entity that carry component."""
        ticks, times, values = [], [], []
        for batch in self.temporal.get(entity, []):
            if component not in batch.schema.names:
                continue
            column = batch.column(component)
            for k in range(batch.num_rows):
                if column[k].is_valid:
                    ticks.append(batch.column("tick")[k].as_py())
                    times.append(batch.column("sim_time")[k].cast(pa.int64()).as_py())
                    values.append(column[k].as_py())
        order = np.argsort(ticks, kind="stable")
        return (
            np.array(ticks)[order],
            np.array(times)[order],
            [values[i] for i in order],
        )

    def scalars(self, entity: str) -> tuple[np.ndarray, np.ndarray]:
        """(ticks, values) of a Scalars entity; values shape (rows, instances)."""
        ticks, _, values = self.rows(entity, "Scalars:scalars")
        return ticks, np.array(values, dtype=float)


def latest_at(ticks: np.ndarray, rows: list, at: np.ndarray) -> list:
    """The latest of rows (logged at ticks, sorted) at or before each tick of at."""
    index = np.searchsorted(ticks, at, side="right") - 1
    assert np.all(index >= 0), "no row at the start"
    return [rows[i] for i in index]


def small_scenario(duration: float = 1.0) -> Scenario:
    """The dynamic scenario on a 30 x 30 sensor grid."""
    return load_scenario(DYNAMIC, ["sensors.grid=[30, 30]"], duration=duration)


def record_small(path: Path, hz: float, frames=None, duration: float = 1.0) -> None:
    """Record a run of :func:`small_scenario` in this process."""
    from masnet_mj.simulation import Simulation

    sim = Simulation(small_scenario(duration))
    recorder = recording.Recorder(sim.info, recording.open_stream(rrd=path), hz=hz, frames=frames)
    sim.run(observers=[recorder])
    recorder.close()
