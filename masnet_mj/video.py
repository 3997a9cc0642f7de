"""Videos of a run: top-down MuJoCo frames with the current cells and robot modes drawn over.

Written with imageio (its ffmpeg plugin for MP4, Pillow for GIF): the optional extra
``masnet-mj[video]``. Neither MuJoCo nor Rerun is imported here: the frames come from
:class:`masnet_mj.camera.TopDownCamera` (a run) or from a recording (``masnet-mj video``).
"""

from __future__ import annotations

import math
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


def overlay(
    frame: np.ndarray,
    cells: list[np.ndarray] | None,
    robots: np.ndarray,
    colors: Sequence[Sequence[int]] | np.ndarray,
    radius: float,
) -> np.ndarray:
    """The frame with the cells' outlines and a ring per robot in its mode's colour.

    Args:
        frame: Shape (h, w, 3) uint8.
        cells: Each cell's polygon in pixels, shape (k, 2); None for none.
        robots: Robot centres in pixels. Shape (n, 2).
        colors: RGB per robot, its mode's colour.
        radius: Ring radius [pixels].
    """
    from PIL import Image, ImageDraw

    image = Image.fromarray(frame)
    draw = ImageDraw.Draw(image)
    for cell in cells or []:
        draw.line([tuple(p) for p in np.vstack([cell, cell[:1]])], fill=(30, 30, 30), width=2)
    for (u, v), color in zip(robots, colors, strict=True):
        box = (u - radius, v - radius, u + radius, v + radius)
        # A dark rim under the coloured ring: it reads on the light floor and on the robot.
        draw.ellipse(box, outline=(20, 20, 20), width=5)
        draw.ellipse(box, outline=tuple(int(c) for c in color), width=3)
    return np.asarray(image)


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
    ) -> None:
        self.path, self.fps, self.rate = path, fps, rate
        self.frames, self.view, self.size = frames, view, size
        # The ring just outside the robot's hull.
        self.radius = 1.3 * hull_radius * pixels_per_metre(view, size)
        self._writer = open_writer(path, fps)
        self._last_slot = -1
        self.written = 0

    def __call__(self, state: TickState) -> None:
        """Write a frame if this tick starts a new frame slot."""
        # The epsilon absorbs rounding of tick * fps / rate, as the recorder's logging slots.
        slot = math.floor(state.tick * self.fps / self.rate + 1e-9)
        if slot <= self._last_slot:
            return
        self._last_slot = slot
        cells = state.cells
        pixel_cells = None if cells is None else [to_pixels(c, self.view, self.size) for c in cells]
        colors = [MODE_COLORS[int(m)] for m in state.targets.modes]
        robots = to_pixels(state.positions, self.view, self.size)
        frame = overlay(self.frames(), pixel_cells, robots, colors, self.radius)
        self._writer.append_data(frame)
        self.written += 1

    def close(self) -> str | None:
        """Finish the file; None, or in one line why it could not be written."""
        try:
            self._writer.close()
        except (OSError, RuntimeError) as exc:
            return f"{self.path}: video not completed: {str(exc).splitlines()[0]}"
        return None
