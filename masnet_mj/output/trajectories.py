"""The robots' paths, for plots without a recording: ``trajectories.npz`` in the run folder.

A NumPy ``.npz`` archive (``numpy.load``), one row per observed tick:

    t             (T,)       float64  simulated time [s]
    positions     (T, n, 2)  float32  robot positions p_i [m]
    targets       (T, n, 2)  float32  the policy's targets [m]
    modes         (T, n)     int8     0 CVT, 1 encroaching
    sources       (T, s, 2)  float32  source positions [m]
    eternal_links (e, 2)     int32    the policy's eternal links (empty if it has none)
    sensors_grid  (2,)       int32    the sensor grid (nx, ny), or (0, 0) for a random layout
    field_t       (2,)       float64  the times of the field images: the first tick, the last [s]
    field         (2, G, G)  float32  the gas density phi at those times on the G x G lattice of
                                      :func:`lattice_axis` (row = y, column = x) [density]

The field images are the density the run had (an evolving gas as it was sprayed away, each
source with its own amplitude and decay), not one recomputed from the scenario, so that a figure
draws the run's field at its time. Older folders have no ``field``.

float32 keeps positions to 0.1 um in a 1 m arena at half the size. While the run goes the rows
are appended to ``.trajectories.partial`` files, so memory stays bounded; the archive is
written once at the end (through a temporary file and a rename).
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path
from typing import Any, BinaryIO

import numpy as np

from masnet_mj.output.files import ordinary_mode
from masnet_mj.tick import DensitySample, RunInfo, TickState

#: Side of the field images' lattice [points]: 100 x 100 float32 is 40 kB per image, and on
#: the paper's 1 m arena with its 100 x 100 sensors the lattice points are the sensors'.
FIELD_LATTICE = 100

_PARTS = {
    "t": np.float64,
    "positions": np.float32,
    "targets": np.float32,
    "modes": np.int8,
    "sources": np.float32,
}


class TrajectoryWriter:
    """An observer that spools each tick's positions, targets, modes and sources to disk.

    Args:
        folder: The run folder.
        info: The run's static description.
    """

    def __init__(self, folder: Path, info: RunInfo) -> None:
        self.folder = folder
        self.info = info
        n, s = info.n_robots, len(info.scenario.sources.positions)
        self._shapes = {
            "t": (),
            "positions": (n, 2),
            "targets": (n, 2),
            "modes": (n,),
            "sources": (s, 2),
        }
        self._files: dict[str, BinaryIO] = {name: open(self._spool(name), "wb") for name in _PARTS}
        self.rows = 0
        # The density at the first observed tick and at the latest one, with their times. A
        # state carries the density only when it changed: the latest carried one holds since.
        self._first: tuple[float, DensitySample] | None = None
        self._last: tuple[float, DensitySample] | None = None

    def _spool(self, name: str) -> Path:
        return self.folder / f".trajectories.{name}.partial"

    def __call__(self, state: TickState) -> None:
        values = {
            "t": state.time,
            "positions": state.positions,
            "targets": state.targets.positions,
            "modes": state.targets.modes,
            "sources": state.sources,
        }
        for name, handle in self._files.items():
            handle.write(np.asarray(values[name], dtype=_PARTS[name]).tobytes())
        self.rows += 1
        latest = state.field if state.field is not None else self._last and self._last[1]
        if latest is not None:
            self._last = (float(state.time), latest)
            self._first = self._first or self._last

    def finish(self) -> Path:
        """Write ``trajectories.npz`` and remove the spools; returns the archive's path."""
        for handle in self._files.values():
            handle.close()
        arrays: dict[str, Any] = {
            name: np.memmap(
                self._spool(name), dtype=dtype, mode="r", shape=(self.rows, *self._shapes[name])
            )
            if self.rows
            else np.zeros((0, *self._shapes[name]), dtype=dtype)
            for name, dtype in _PARTS.items()
        }
        sensors = self.info.scenario.sensors
        arrays["eternal_links"] = np.asarray(self.info.eternal_links, dtype=np.int32).reshape(-1, 2)
        arrays["sensors_grid"] = np.array(
            sensors.grid if sensors.layout == "grid" else (0, 0), dtype=np.int32
        )
        arrays.update(self._field_images())
        path = self.folder / "trajectories.npz"
        fd, tmp = tempfile.mkstemp(dir=self.folder, prefix=".trajectories.", suffix=".npz")
        try:
            with os.fdopen(fd, "wb") as handle:
                np.savez(handle, allow_pickle=False, **arrays)
            os.chmod(tmp, ordinary_mode())
            os.replace(tmp, path)
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise
        self.discard()
        return path

    def _field_images(self) -> dict[str, np.ndarray]:
        """``field_t`` and ``field`` (see the module docstring); none if no state had a field."""
        if self._first is None or self._last is None:
            return {}
        axis = lattice_axis(self.info.arena_size)
        xx, yy = np.meshgrid(axis, axis)
        points = np.column_stack([xx.ravel(), yy.ravel()])
        shape = (FIELD_LATTICE, FIELD_LATTICE)
        images = [sample.sample(points).reshape(shape) for _, sample in (self._first, self._last)]
        with np.errstate(over="ignore"):
            # A diverged run's overflowing gas (beyond float32's 3.4e38) is kept as inf: the
            # summary says the run diverged, and the figure leaves those points blank.
            field = np.asarray(images, dtype=np.float32)
        return {
            "field_t": np.array([self._first[0], self._last[0]], dtype=np.float64),
            "field": field,
        }

    def discard(self) -> None:
        """Remove the spool files."""
        for handle in self._files.values():
            handle.close()
        for name in _PARTS:
            self._spool(name).unlink(missing_ok=True)


def lattice_axis(arena_size: float, points: int = FIELD_LATTICE) -> np.ndarray:
    """The centres of ``points`` equal slices of [0, arena_size]. Shape (points,) [m]."""
    return (np.arange(points) + 0.5) * (arena_size / points)
