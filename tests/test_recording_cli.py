"""The command line's recording options: --rrd, --rrd-hz, --render, --spawn, and ``view``."""

from __future__ import annotations

import ctypes.util
import io
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from rrd_helpers import DYNAMIC, MASNET, ROOT, Recording, masnet, rrd_verify


def rendered_run(
    rrd: Path, out: Path, duration: str, grid: str, env: dict[str, str]
) -> subprocess.CompletedProcess[str]:
    """A short recorded run of the dynamic scenario with --render, under the given environment."""
    return masnet(
        "run",
        str(DYNAMIC),
        "--duration",
        duration,
        "--set",
        grid,
        "--out",
        str(out),
        "--rrd",
        str(rrd),
        "--render",
        env=env,
    )


def test_unwritable_rrd_path_is_one_line_error_before_run(tmp_path: Path) -> None:
    blocker = tmp_path / "not_a_folder"
    blocker.write_text("a file where the recording's folder should be\n")
    out = tmp_path / "out"
    done = masnet(
        "run", str(DYNAMIC), "--duration", "0.1", "--out", str(out), "--rrd", str(blocker / "r.rrd")
    )
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and "r.rrd" in lines[0] and "not a folder" in lines[0], done.stderr
    assert not out.exists(), "the run started"


def test_render_without_recording_is_rejected() -> None:
    done = masnet("run", str(DYNAMIC), "--duration", "0.1", "--render")
    assert done.returncode == 2
    assert done.stderr.strip() == "masnet-mj: --render: needs --rrd FILE or --spawn"


def test_logging_rate_must_be_positive(tmp_path: Path) -> None:
    done = masnet("run", str(DYNAMIC), "--rrd", str(tmp_path / "r.rrd"), "--rrd-hz", "0")
    assert done.returncode == 2
    assert done.stderr.strip() == "masnet-mj: --rrd-hz: must be a positive number of Hz, got 0.0"


def test_view_of_missing_file_is_one_line_error(tmp_path: Path) -> None:
    done = masnet("view", str(tmp_path / "nothing.rrd"))
    assert done.returncode == 2
    assert done.stderr.strip() == f"masnet-mj: {tmp_path / 'nothing.rrd'}: no such recording"


def test_recording_off_never_imports_rerun(tmp_path: Path) -> None:
    code = (
        "import sys; from masnet_mj.cli import main; "
        f"status = main(['run', {str(DYNAMIC)!r}, '--duration', '0.1', "
        f"'--set', 'sensors.grid=[20, 20]', '--out', {str(tmp_path)!r}]); "
        "print(status, 'rerun' in sys.modules)"
    )
    done = subprocess.run(
        [sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=120
    )
    assert done.stdout.strip().splitlines()[-1] == "0 False", done.stdout + done.stderr


def test_ctrl_c_leaves_loadable_recording_and_interrupted_summary(tmp_path: Path) -> None:
    rrd, out = tmp_path / "run.rrd", tmp_path / "out"
    child = subprocess.Popen(
        [*MASNET, "run", str(DYNAMIC), "--duration", "600", "--out", str(out), "--rrd", str(rrd)],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        # The static part is ~40 kB; past 150 kB the loop has logged frames. The recording
        # grows beside its name until it is complete.
        partial = rrd.with_name(f".{rrd.name}.partial")
        deadline = time.monotonic() + 120
        while not (partial.exists() and partial.stat().st_size > 150_000):
            assert child.poll() is None, child.communicate()
            assert time.monotonic() < deadline, "the recording never grew"
            time.sleep(0.1)
        child.send_signal(signal.SIGINT)
        _, stderr = child.communicate(timeout=120)
    finally:
        if child.poll() is None:
            child.kill()
    assert child.returncode == 130, stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["interrupted"] is True
    assert 0.0 < summary["sim_time_s"] < 600.0
    done = rrd_verify(rrd)
    assert done.returncode == 0, done.stdout + done.stderr
    rec = Recording(rrd)
    ticks, _, _ = rec.rows("/arena/robots", "Points2D:positions")
    h1_ticks, _ = rec.scalars("/metrics/h1")
    # The buffered series rows were sent before the file was closed: every frame has its row,
    # except the frame that Ctrl-C cut short (its robots may be logged, its row not yet).
    assert len(ticks) - 1 <= len(h1_ticks) <= len(ticks)
    np.testing.assert_array_equal(h1_ticks, ticks[: len(h1_ticks)])
    assert ticks[-1] / 50.0 <= summary["sim_time_s"]


@pytest.mark.skipif(
    ctypes.util.find_library("OSMesa") is None,
    reason="no OSMesa library for offscreen rendering (Debian: apt-get install libosmesa6)",
)
def test_render_logs_one_top_down_frame_per_logged_tick(tmp_path: Path) -> None:
    rrd, out = tmp_path / "run.rrd", tmp_path / "out"
    # Headless and MUJOCO_GL unset: the command line must pick a backend itself.
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "MUJOCO_GL")}
    done = rendered_run(rrd, out, "0.5", "sensors.grid=[30, 30]", env)
    assert done.returncode == 0, done.stderr
    rec = Recording(rrd)
    ticks, _, _ = rec.rows("/arena/robots", "Points2D:positions")
    frame_ticks, _, blobs = rec.rows("/camera/top_down", "EncodedImage:blob")
    np.testing.assert_array_equal(frame_ticks, ticks)
    from PIL import Image

    image = Image.open(io.BytesIO(bytes(blobs[-1][0])))
    assert image.format == "JPEG" and image.size == (480, 480)
    # Not a blank frame: the walls, floor and robots differ in brightness.
    assert np.asarray(image.convert("L")).std() > 10


def test_render_without_gl_backend_says_so_and_records_without_frames(tmp_path: Path) -> None:
    rrd, out = tmp_path / "run.rrd", tmp_path / "out"
    # GLFW with no display cannot make a context: the stand-in for a machine without GL.
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    env["MUJOCO_GL"] = "glfw"
    done = rendered_run(rrd, out, "0.2", "sensors.grid=[20, 20]", env)
    assert done.returncode == 0, done.stderr
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("masnet-mj: --render: no OpenGL backend")
    rec = Recording(rrd)
    assert "/camera/top_down" not in rec.entities
    assert "/arena/robots" in rec.entities
