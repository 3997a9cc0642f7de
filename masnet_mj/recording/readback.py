"""A recording read back: what a video of it needs (camera frames, cells, robots, modes, the
gas field's heat map).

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
#: The heat map of the gas density (``Recorder.log_field``), an RGB image over the arena.
_FIELD = "/arena/field"


@dataclass
class Layers:
    """Rows (sim_time [ns], value) of each layer, sorted by time."""

    frames: list[tuple[int, bytes]] = field(default_factory=list)
    cells: list[tuple[int, list[np.ndarray]]] = field(default_factory=list)
    robots: list[tuple[int, np.ndarray]] = field(default_factory=list)
    colors: list[tuple[int, np.ndarray]] = field(default_factory=list)
    #: The heat map of the gas density as logged: RGB, row r along y = (r + 0.5) size / rows
    #: (row 0 at y ~ 0), column c along x likewise. Each shape (rows, columns, 3) uint8.
    field: list[tuple[int, np.ndarray]] = field(default_factory=list)
    #: The robots' radius [m] (their static radii), None if not recorded.
    hull_radius: float | None = None
    #: The arena's side [m] (the static boundary square), None if not recorded.
    arena_size: float | None = None

    def sort(self) -> None:
        for rows in (self.frames, self.cells, self.robots, self.colors, self.field):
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


def _heat_map(buffer: Any, image_format: Any) -> np.ndarray | None:
    """An RGB uint8 ``rr.Image`` row as an array, shape (height, width, 3); None otherwise."""
    if not buffer or not image_format:
        return None
    pixels = np.asarray(buffer[0], dtype=np.uint8)
    height, width = image_format[0]["height"], image_format[0]["width"]
    if pixels.size != height * width * 3:  # not the recorder's 8-bit RGB image
        return None
    return pixels.reshape(height, width, 3)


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
        if not chunk.is_static and chunk.entity_path == _FIELD:
            batch = chunk.to_record_batch()
            if "Image:buffer" in batch.schema.names and "Image:format" in batch.schema.names:
                times = batch.column("sim_time").to_numpy().astype(np.int64)
                buffers, formats = batch.column("Image:buffer"), batch.column("Image:format")
                for k in range(batch.num_rows):
                    image = _heat_map(buffers[k].as_py(), formats[k].as_py())
                    if image is not None:
                        layers.field.append((int(times[k]), image))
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
