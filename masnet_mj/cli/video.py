"""``masnet-mj video RUN.rrd --out FILE``, and the ``--video FILE`` option of ``run``.

Both write top-down MuJoCo frames with the current cells and the robots' modes drawn over
them (:mod:`masnet_mj.video`), as MP4 or GIF, with the optional extra ``masnet-mj[video]``.
``run --video`` renders the frames during the run (offscreen, OSMesa or EGL headless);
``video RUN.rrd`` takes them from a recording made with ``--render``.
"""

from __future__ import annotations

import argparse
import math
import os
from pathlib import Path
from typing import Any

from masnet_mj import versions
from masnet_mj.exceptions import OutputError


def prepare_headless_gl() -> None:
    """Pick MuJoCo's OpenGL backend for offscreen frames; must run before MuJoCo is imported.

    A user's MUJOCO_GL is kept. With a display, MuJoCo's default (GLFW) is kept. Headless,
    OSMesa is chosen where its library is installed (software, works everywhere), else EGL.
    """
    import ctypes.util

    if os.environ.get("MUJOCO_GL") or os.environ.get("DISPLAY"):
        return
    for backend, library in (("osmesa", "OSMesa"), ("egl", "EGL")):
        if ctypes.util.find_library(library):
            os.environ["MUJOCO_GL"] = backend
            return


def _fps(text: str) -> float:
    value = float(text)
    if not (value > 0 and math.isfinite(value)):
        raise argparse.ArgumentTypeError(
            f"must be a positive number of frames per second, got {text}"
        )
    return value


def add_video_options(group: Any) -> None:
    """``--video FILE`` and ``--video-fps FPS``, for ``run``'s argument group."""
    from masnet_mj.video import DEFAULT_FPS

    group.add_argument(
        "--video",
        type=Path,
        metavar="FILE",
        help="write a top-down video of the run with cells and modes drawn over (.mp4 or .gif)",
    )
    group.add_argument(
        "--video-fps",
        type=_fps,
        default=DEFAULT_FPS,
        metavar="FPS",
        help=f"frames per simulated second, also the playback rate (default {DEFAULT_FPS:g})",
    )
    group.add_argument(
        "--video-field",
        action="store_true",
        help="draw the gas density under the robots in the --video frames",
    )


def check_video_file(path: Path, flag: str = "--video") -> None:
    """Reject, before the run, a video path of the wrong kind, not writable, or with no
    encoder for it; an existing file at ``path`` is left as it is.
    """
    import tempfile

    from masnet_mj.output import probe_file
    from masnet_mj.video import SUFFIXES, open_writer

    if path.suffix.lower() not in SUFFIXES:
        raise OutputError(f"{path}: a video must end in .mp4 or .gif")
    if path.is_dir():
        raise OutputError(f"{path}: is a folder")
    probe_file(path, flag)  # creatable or replaceable, tried for real
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        # The encoder, tried on a file of its own: imageio writes nothing until a frame.
        fd, trial = tempfile.mkstemp(dir=path.parent, prefix=".masnet-probe-", suffix=path.suffix)
        os.close(fd)
    except OSError as exc:
        raise OutputError(f"{flag} {path}: cannot be written ({exc.strerror})") from None
    try:
        open_writer(Path(trial), 1.0).close()
    finally:
        Path(trial).unlink(missing_ok=True)


def check_video_options(args: argparse.Namespace) -> bool:
    """Validate --video before the world is built (and MuJoCo imported); True if given."""
    if args.video is None:
        if getattr(args, "video_field", False):
            raise OutputError("--video-field: draws into the --video frames; give --video FILE")
        return False
    prepare_headless_gl()
    check_video_file(args.video)
    return True


class RunVideo:
    """The observer that ``run --video`` adds, and its camera; :meth:`close` after the run."""

    def __init__(self, sim: Any, path: Path, fps: float, field: bool = False) -> None:
        from masnet_mj.camera import TopDownCamera
        from masnet_mj.video import VideoWriter

        self.camera = TopDownCamera(sim.world)
        try:
            self.writer = VideoWriter(
                path,
                fps,
                sim.scenario.control.rate,
                self.camera.render,
                self.camera.view,
                self.camera.size,
                sim.info.hull_radius,
                sim.info.arena_size,
                field,
            )
        except BaseException:
            self.camera.close()
            raise

    def __call__(self, state: Any) -> None:
        self.writer(state)

    def close(self) -> str | None:
        """Finish the video; None, or in one line why it is incomplete."""
        failure = self.writer.close()
        self.camera.close()
        return failure


def make_video_writer(args: argparse.Namespace, sim: Any) -> RunVideo | None:
    """The ``--video`` observer of this run, or None without ``--video``.

    Raises:
        RenderUnavailable: If no OpenGL backend can render (a MasnetError: one line, exit 2).
    """
    if args.video is None:
        return None
    return RunVideo(sim, args.video, args.video_fps, getattr(args, "video_field", False))


def add_parser(sub: Any) -> None:
    """The ``video`` subcommand."""
    video = sub.add_parser("video", help="write a video of a recording made with --render")
    video.add_argument("rrd", type=Path, metavar="RUN.rrd", help="a recording made with --render")
    video.add_argument("--out", type=Path, required=True, metavar="FILE", help=".mp4 or .gif")
    video.add_argument(
        "--fps",
        type=_fps,
        default=None,
        metavar="FPS",
        help="frames per simulated second (default: the recording's logging rate)",
    )
    video.add_argument(
        "--field",
        action="store_true",
        help="draw the gas density under the robots, as the recording's heat map shows it",
    )


def main(args: argparse.Namespace) -> int:
    """Write the video; returns the exit status."""
    from masnet_mj.output import check_distinct, writing

    if not args.rrd.is_file():
        raise OutputError(f"{args.rrd}: no such recording")
    check_distinct(
        None, None, video=args.out, inputs=[("the recording", args.rrd)], video_flag="--out"
    )
    versions.check_supported("rerun-sdk", "masnet-mj video")
    check_video_file(args.out, "--out")
    with writing(f"--out {args.out}"):
        frames = write_video_of_recording(args.rrd, args.out, args.fps, field=args.field)
    print(f"wrote {args.out} ({frames} frames)")
    return 0


def write_video_of_recording(
    rrd: Path, out: Path, fps: float | None, *, field: bool = False
) -> int:
    """Write the camera frames of rrd, overlaid, to out; returns the number of frames.

    Args:
        rrd: A recording made with ``--render``.
        out: The video (.mp4 or .gif).
        fps: Frames per simulated second; None: every recorded frame, at the logging rate.
        field: Draw the gas density under the robots: the recording's heat map
            (``arena/field``, the viewer's colours: viridis from the threshold s0 to the
            largest density, grey below s0), the latest one at each frame's time.

    Raises:
        OutputError: If the recording holds no camera frames, or (``field``) no heat map.
    """
    import io

    import numpy as np
    from PIL import Image

    from masnet_mj.camera import arena_view
    from masnet_mj.recording.readback import latest, read_layers
    from masnet_mj.video import open_writer, overlay, pixels_per_metre, to_pixels

    try:
        layers = read_layers(rrd)
    except Exception as exc:  # rerun's own errors for a file that is not a whole recording
        reason = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise OutputError(f"{rrd}: not a readable recording ({reason})") from None
    if not layers.frames:
        raise OutputError(f"{rrd}: holds no camera frames; record it with --render")
    if field and not layers.field:
        raise OutputError(
            f"{rrd}: holds no gas field (arena/field) to draw with --field; record the run "
            "with masnet-mj run --rrd"
        )
    times = np.array([t for t, _ in layers.frames], dtype=np.int64)
    if fps is None:
        # The logging rate, from the spacing of the frames (sim_time is in nanoseconds).
        fps = 1e9 / float(np.median(np.diff(times))) if len(times) > 1 else 1.0
    # The frame at the start of each 1/fps slot; the epsilon absorbs rounding as in the run.
    slots = np.floor(times * (fps / 1e9) + 1e-9).astype(np.int64)
    keep = np.flatnonzero(np.r_[True, np.diff(slots) > 0])
    view = arena_view(layers.arena_size or 1.0)  # 1 m, the paper's arena, if not recorded
    # The robots' radius as recorded; 4 cm (a robot's) in a recording without it.
    hull_radius = layers.hull_radius or 0.04
    arena_size = layers.arena_size or 1.0
    floors: dict[int, tuple[np.ndarray, np.ndarray]] = {}  # by frame size: computed once
    writer = open_writer(out, fps)
    try:
        for k in keep:
            time, blob = layers.frames[k]
            frame = np.asarray(Image.open(io.BytesIO(blob)).convert("RGB"))
            size = frame.shape[0]
            robots = latest(layers.robots, time)
            colors = latest(layers.colors, time)
            cells = latest(layers.cells, time)
            pixel_cells = None if cells is None else [to_pixels(c, view, size) for c in cells]
            robot_pixels = to_pixels(robots if robots is not None else np.zeros((0, 2)), view, size)
            colors = colors if colors is not None else np.full((len(robot_pixels), 3), 255)
            ring = 1.3 * hull_radius * pixels_per_metre(view, size)
            heat_map = latest(layers.field, time) if field else None
            underlay = _underlay(heat_map, view, size, arena_size, floors)
            # sim_time is in nanoseconds.
            frame = overlay(frame, pixel_cells, robot_pixels, colors, ring, time=time / 1e9,
                            underlay=underlay)  # fmt: skip
            writer.append_data(frame)
    finally:
        writer.close()
    return len(keep)


def _underlay(
    heat_map: Any, view: Any, size: int, arena_size: float, floors: dict[int, Any]
) -> Any:
    """The heat map's underlay of a frame of side ``size``, or None without a heat map; the
    floor points of each frame size are computed once, in ``floors``."""
    from masnet_mj.video import floor_pixels, heat_map_underlay

    if heat_map is None:
        return None
    if size not in floors:
        floors[size] = floor_pixels(view, size, arena_size)
    return heat_map_underlay(heat_map, floors[size], size, arena_size)


__all__ = [
    "RunVideo",
    "add_parser",
    "add_video_options",
    "check_video_options",
    "main",
    "make_video_writer",
    "prepare_headless_gl",
]
