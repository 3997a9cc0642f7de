"""Videos of a run: top-down MuJoCo frames with the current cells and robot modes drawn over.

Written with imageio (its ffmpeg plugin for MP4, Pillow for GIF): the optional extra
``masnet-mj[video]``. Neither MuJoCo nor Rerun is imported here: the frames come from
:class:`masnet_mj.camera.TopDownCamera` (a run) or from a recording (``masnet-mj video``).
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from masnet_mj.exceptions import MasnetError

if TYPE_CHECKING:
    from collections.abc import Callable

    from masnet_mj.tick import TickState

#: Default frame rate [frames per simulated second]; the video plays at the same rate, so it
#: runs in simulated real time.
DEFAULT_FPS = 20.0
#: Robot outline colour by mode, as in the recording: CVT light blue, encroach orange.
MODE_COLORS = ((120, 180, 255), (255, 160, 40))
SUFFIXES = (".mp4", ".gif")


class EncoderUnavailable(MasnetError):
    """No video encoder is installed; the message says how to get one."""


def pixels_per_metre(view: Sequence[float], size: int) -> float:
    """Scale of the top-down frame on the floor [pixels / m]; view as in :func:`to_pixels`."""
    _, _, height, fovy = view
    # A pinhole looking straight down: the frame spans height * tan(fovy / 2) either side.
    return size / (2.0 * height * math.tan(math.radians(fovy) / 2.0))


def to_pixels(points: np.ndarray, view: Sequence[float], size: int) -> np.ndarray:
    """Arena points [m] onto the top-down camera's frame [pixels], row 0 at the top.

    Args:
        points: Shape (k, 2) [m], on the floor (z = 0).
        view: (x, y, height, fovy) of the camera, see :func:`masnet_mj.camera.top_down_view`.
        size: Side of the square frame [pixels].

    Returns:
        (column, row) of each point. Shape (k, 2) float.
    """
    x, y, _, _ = view
    scale = pixels_per_metre(view, size)
    points = np.asarray(points, dtype=float).reshape(-1, 2)
    return np.stack(
        [size / 2 + (points[:, 0] - x) * scale, size / 2 - (points[:, 1] - y) * scale], axis=1
    )


def from_pixels(pixels: np.ndarray, view: Sequence[float], size: int) -> np.ndarray:
    """The inverse of :func:`to_pixels`: frame points [pixels] onto the floor [m].

    Args:
        pixels: (column, row) of each point. Shape (k, 2).
        view: (x, y, height, fovy) of the camera.
        size: Side of the square frame [pixels].

    Returns:
        Arena points. Shape (k, 2) [m].
    """
    x, y, _, _ = view
    scale = pixels_per_metre(view, size)
    pixels = np.asarray(pixels, dtype=float).reshape(-1, 2)
    return np.stack(
        [x + (pixels[:, 0] - size / 2) / scale, y - (pixels[:, 1] - size / 2) / scale], axis=1
    )


def floor_pixels(
    view: Sequence[float], size: int, arena_size: float
) -> tuple[np.ndarray, np.ndarray]:
    """Where each pixel's centre is on the floor, and whether that is in the arena.

    Returns:
        (points shape (size * size, 2) [m], row by row; inside shape (size * size,) bool).
    """
    rows, cols = np.mgrid[0:size, 0:size]
    points = from_pixels(np.column_stack([cols.ravel() + 0.5, rows.ravel() + 0.5]), view, size)
    return points, np.all((points >= 0.0) & (points <= arena_size), axis=1)


def field_underlay(
    phi: np.ndarray, inside: np.ndarray, size: int, peak: float
) -> tuple[np.ndarray, np.ndarray]:
    """The gas density as colours for the frame's pixels on the arena's floor.

    Args:
        phi: The density at each pixel's centre (:func:`floor_pixels`), 0 off the arena.
            Shape (size * size,) [density].
        inside: Which pixels are on the arena. Shape (size * size,) bool.
        size: Side of the square frame [pixels].
        peak: The top of the colour scale [density] (0 .. peak, the scale of the
            configuration figure).

    Returns:
        (colours shape (size, size, 3) float in 0..255, opacity shape (size, size) in 0..1:
        :data:`FIELD_OPACITY` on the arena's floor, 0 off it).
    """
    from matplotlib import colormaps

    # An empty field (all clean) still gets a scale: 0 .. 1 instead of 0 .. 0.
    level = np.clip(phi / (peak if peak > 0 else 1.0), 0.0, 1.0)
    colours = 255.0 * colormaps["YlOrBr"](level)[:, :3]
    return colours.reshape(size, size, 3), (FIELD_OPACITY * inside).reshape(size, size)


#: How much of the floor's pixel the gas underlay replaces.
FIELD_OPACITY = 0.6


def heat_map_underlay(
    heat_map: np.ndarray, floor: tuple[np.ndarray, np.ndarray], size: int, arena_size: float
) -> tuple[np.ndarray, np.ndarray]:
    """A recording's heat map of the gas (its own colours) as the underlay of a frame.

    Args:
        heat_map: RGB over the arena, row r along y = (r + 0.5) arena_size / rows (row 0 at
            y ~ 0), column c along x likewise. Shape (rows, columns, 3) uint8.
        floor: Where each frame pixel's centre is on the floor, and whether that is in the
            arena (:func:`floor_pixels`).
        size: Side of the square frame [pixels].
        arena_size: Side of the arena [m].

    Returns:
        (colours, opacity) as :func:`field_underlay`'s: each pixel takes the heat map's cell
        under it.
    """
    points, inside = floor
    rows, columns = heat_map.shape[:2]
    col = np.clip((points[:, 0] / arena_size * columns).astype(np.intp), 0, columns - 1)
    row = np.clip((points[:, 1] / arena_size * rows).astype(np.intp), 0, rows - 1)
    colours = heat_map[row, col].astype(float)
    return colours.reshape(size, size, 3), (FIELD_OPACITY * inside).reshape(size, size)


#: Above this many robots the rings carry no ids (as the configuration figure).
ID_LIMIT = 30
#: The legend's words for the ring colours, in the order of :data:`MODE_COLORS`.
MODE_NAMES = ("CVT", "encroaching")


def overlay(
    frame: np.ndarray,
    cells: list[np.ndarray] | None,
    robots: np.ndarray,
    colors: Sequence[Sequence[int]] | np.ndarray,
    radius: float,
    *,
    time: float | None = None,
    ids: bool = True,
    underlay: tuple[np.ndarray, np.ndarray] | None = None,
) -> np.ndarray:
    """The frame with the cells' outlines, a ring per robot in its mode's colour, the robots'
    ids, the time and a legend of the ring colours; the gas density under them on request.

    Args:
        frame: Shape (h, w, 3) uint8.
        cells: Each cell's polygon in pixels, shape (k, 2); None for none.
        robots: Robot centres in pixels. Shape (n, 2).
        colors: RGB per robot, its mode's colour.
        radius: Ring radius [pixels].
        time: Simulated time [s], stamped top left; None for none.
        ids: Whether to write each robot's index beside its ring (never above
            :data:`ID_LIMIT` robots, where they would cover the arena).
        underlay: (colours, opacity) of :func:`field_underlay`, blended into the frame
            before anything is drawn; None for the frame as rendered.
    """
    from PIL import Image, ImageDraw, ImageFont

    if underlay is not None:
        colours, opacity = underlay
        mixed = frame * (1.0 - opacity[..., None]) + colours * opacity[..., None]
        frame = np.clip(np.rint(mixed), 0, 255).astype(np.uint8)
    image = Image.fromarray(frame)
    draw = ImageDraw.Draw(image)
    font = ImageFont.load_default(size=max(10, frame.shape[0] // 36))
    for cell in cells or []:
        draw.line([tuple(p) for p in np.vstack([cell, cell[:1]])], fill=(30, 30, 30), width=2)
    for (u, v), color in zip(robots, colors, strict=True):
        box = (u - radius, v - radius, u + radius, v + radius)
        # A dark rim under the coloured ring: it reads on the light floor and on the robot.
        draw.ellipse(box, outline=(20, 20, 20), width=5)
        draw.ellipse(box, outline=tuple(int(c) for c in color), width=3)
    if ids and len(robots) <= ID_LIMIT:
        for i, (u, v) in enumerate(robots):
            draw.text((u + radius, v - radius), str(i), fill=(0, 0, 0), font=font,
                      anchor="lb", stroke_width=2, stroke_fill=(255, 255, 255))  # fmt: skip
    _stamp(draw, font, frame.shape[0], time)
    return np.asarray(image)


def _stamp(draw: Any, font: Any, size: int, time: float | None) -> None:
    """The time top left and the ring colours' legend bottom left, in the frame's margin."""
    pad = max(4, size // 96)
    if time is not None:
        draw.text((pad, pad), f"t = {time:.2f} s", fill=(255, 255, 255), font=font,
                  stroke_width=2, stroke_fill=(0, 0, 0))  # fmt: skip
    ring = font.size // 2
    u, v = pad + ring, size - pad - ring
    for color, name in zip(MODE_COLORS, MODE_NAMES, strict=True):
        draw.ellipse((u - ring, v - ring, u + ring, v + ring), outline=(20, 20, 20), width=4)
        draw.ellipse((u - ring, v - ring, u + ring, v + ring), outline=color, width=2)
        draw.text((u + ring + pad, v), name, fill=(255, 255, 255), font=font, anchor="lm",
                  stroke_width=2, stroke_fill=(0, 0, 0))  # fmt: skip
        u += ring + 2 * pad + int(draw.textlength(name, font=font)) + 2 * ring


def open_writer(path: Path, fps: float) -> Any:
    """An imageio writer of path (.mp4 or .gif) at fps.

    Raises:
        EncoderUnavailable: If imageio or, for MP4, its ffmpeg plugin is not installed.
    """
    hint = "install it with: pip install 'masnet-mj[video]'"
    try:
        import imageio.v2 as imageio
    except ImportError:
        raise EncoderUnavailable(f"{path}: no video encoder (imageio); {hint}") from None
    if path.suffix.lower() == ".gif":
        # GIF frame times are in whole centiseconds; loop=0 repeats for ever.
        return imageio.get_writer(path, mode="I", duration=1000.0 / fps, loop=0)
    try:
        import imageio_ffmpeg  # noqa: F401
    except ImportError:
        raise EncoderUnavailable(f"{path}: no MP4 encoder (imageio-ffmpeg); {hint}") from None
    # yuv420p H.264 plays everywhere (browsers, phones); frame sides are kept multiples of 16.
    return imageio.get_writer(
        path, fps=fps, codec="libx264", quality=7, pixelformat="yuv420p", macro_block_size=16
    )


class VideoWriter:
    """An observer of a run that writes one overlaid camera frame per frame slot.

    Args:
        path: The video file, .mp4 or .gif.
        fps: Frames per simulated second (also the playback rate).
        rate: The control rate [Hz].
        frames: Renders the current camera frame, shape (size, size, 3) uint8.
        view: The camera's (x, y, height, fovy), for :func:`to_pixels`.
        size: The frames' side [pixels].
        hull_radius: The robots' radius [m].
        arena_size: The arena's side [m] (for ``field``).
        field: Whether to draw the gas density under the robots, on a scale from 0 to the
            largest density seen so far in the run.

    Raises:
        EncoderUnavailable: If no encoder is installed.
    """

    def __init__(
        self,
        path: Path,
        fps: float,
        rate: float,
        frames: Callable[[], np.ndarray],
        view: Sequence[float],
        size: int,
        hull_radius: float,
        arena_size: float = 1.0,
        field: bool = False,
    ) -> None:
        self.path, self.fps, self.rate = path, fps, rate
        self.frames, self.view, self.size = frames, view, size
        # The ring just outside the robot's hull.
        self.radius = 1.3 * hull_radius * pixels_per_metre(view, size)
        self._floor = floor_pixels(view, size, arena_size) if field else None
        self._phi: np.ndarray | None = None
        self._peak = 0.0
        # The frames go to a hidden file beside ``path`` (its suffix kept: it names the
        # format), renamed to ``path`` once the encoder has finished it: a run killed while it
        # writes leaves no half video under the name the user gave.
        self.partial = path.with_name(f".{path.stem}.partial{path.suffix}")
        self._writer = open_writer(self.partial, fps)
        self._last_slot = -1
        self.written = 0

    def __call__(self, state: TickState) -> None:
        """Write a frame if this tick starts a new frame slot."""
        if self._floor is not None and state.field is not None:
            # The density changed: sample it once on the floor's pixels, until it changes.
            points, inside = self._floor
            self._phi = np.zeros(len(points))
            self._phi[inside] = state.field.sample(points[inside])
            self._peak = max(self._peak, float(self._phi.max()))
        # The epsilon absorbs rounding of tick * fps / rate, as the recorder's logging slots.
        slot = math.floor(state.tick * self.fps / self.rate + 1e-9)
        if slot <= self._last_slot:
            return
        self._last_slot = slot
        cells = state.cells
        pixel_cells = None if cells is None else [to_pixels(c, self.view, self.size) for c in cells]
        colors = [MODE_COLORS[int(m)] for m in state.targets.modes]
        robots = to_pixels(state.positions, self.view, self.size)
        underlay = None
        if self._floor is not None and self._phi is not None:
            underlay = field_underlay(self._phi, self._floor[1], self.size, self._peak)
        frame = overlay(self.frames(), pixel_cells, robots, colors, self.radius,
                        time=state.time, underlay=underlay)  # fmt: skip
        self._writer.append_data(frame)
        self.written += 1

    def close(self) -> str | None:
        """Finish the file and move it to its name; None, or in one line why it could not be
        written (then nothing is left of it)."""
        try:
            self._writer.close()
            os.replace(self.partial, self.path)
        except (OSError, RuntimeError) as exc:
            self.partial.unlink(missing_ok=True)
            return f"{self.path}: video not completed: {str(exc).splitlines()[0]}"
        return None
