"""A recording read back: what a video of it needs (camera frames, cells, robots, modes).

Read with ``rerun.chunk.RrdReader``, one pass over the file's chunks; each layer is a list of
(sim_time [ns], value) rows sorted by time, so a frame takes the latest row at its time.
"""

from __future__ import annotations

import bisect
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

_LAYERS = {
    "/camera/top_down": ("frames", "EncodedImage:blob"),
    "/arena/cells": ("cells", "LineStrips2D:strips"),
    "/arena/robots": ("robots", "Points2D:positions"),
}
_COLORS = "Points2D:colors"


@dataclass
class Layers:
    """Rows (sim_time [ns], value) of each layer, sorted by time."""

    frames: list[tuple[int, bytes]] = field(default_factory=list)
    cells: list[tuple[int, list[np.ndarray]]] = field(default_factory=list)
    robots: list[tuple[int, np.ndarray]] = field(default_factory=list)
    colors: list[tuple[int, np.ndarray]] = field(default_factory=list)
    #: The robots' radius [m] (their static radii), None if not recorded.
    hull_radius: float | None = None
    #: The arena's side [m] (the static boundary square), None if not recorded.
    arena_size: float | None = None

    def sort(self) -> None:
        for rows in (self.frames, self.cells, self.robots, self.colors):
            rows.sort(key=lambda row: row[0])


def latest(rows: list[tuple[int, Any]], time: int) -> Any:
    """The value of the latest row at or before time, or None."""
    index = bisect.bisect_right([row[0] for row in rows], time) - 1
    return rows[index][1] if index >= 0 else None


def _value(name: str, cell: Any) -> Any:
    if name == "frames":
        return bytes(cell[0])
    if name == "cells":
        return [np.asarray(strip, dtype=float) for strip in cell]
    return np.asarray(cell, dtype=float).reshape(-1, 2)


def _rgb(packed: list[int]) -> np.ndarray:
    """Rerun's colours, 0xRRGGBBAA, as RGB. Shape (n, 3) uint8."""
    values = np.asarray(packed, dtype=np.uint32)
    return np.stack([(values >> s) & 255 for s in (24, 16, 8)], axis=1).astype(np.uint8)


def read_layers(path: Path) -> Layers:
    """The layers of the recording at path, in one pass."""
    from rerun.chunk import RrdReader

    layers = Layers()
    for chunk in RrdReader(path).stream():
        if chunk.is_static and chunk.entity_path == "/arena/robots":
            radii = chunk.to_record_batch().column("Points2D:radii")
            layers.hull_radius = float(radii[0].as_py()[0])
        if chunk.is_static and chunk.entity_path == "/arena/boundary":
            strips = chunk.to_record_batch().column("LineStrips2D:strips")
            layers.arena_size = float(np.max(np.asarray(strips[0].as_py()[0], dtype=float)))
        if chunk.is_static or chunk.entity_path not in _LAYERS:
            continue
        name, component = _LAYERS[chunk.entity_path]
        batch = chunk.to_record_batch()
        names = batch.schema.names
        times = batch.column("sim_time").to_numpy().astype(np.int64)
        for wanted, rows, convert in (
            (component, getattr(layers, name), lambda c, n=name: _value(n, c)),
            (_COLORS, layers.colors, _rgb),
        ):
            if wanted not in names or (wanted == _COLORS and name != "robots"):
                continue
            column = batch.column(wanted)
            rows.extend(
                (int(times[k]), convert(column[k].as_py()))
                for k in range(batch.num_rows)
                if column[k].is_valid
            )
    layers.sort()
    return layers
