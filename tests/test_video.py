"""Videos: ``run --video`` (the observer) and ``masnet-mj video RUN.rrd`` write playable files."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from rrd_helpers import DYNAMIC, ROOT, masnet

from masnet_mj.video import pixels_per_metre, to_pixels

iio = pytest.importorskip("imageio.v3", reason="needs the video extra: masnet-mj[video]")
pytest.importorskip("imageio_ffmpeg", reason="needs the video extra: masnet-mj[video]")


def headless_env() -> dict[str, str]:
    return {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "MUJOCO_GL")}


def test_top_down_projection_puts_the_arena_centre_mid_frame_and_y_up() -> None:
    view = (0.5, 0.5, 1.45, 45.0)
    px = to_pixels(np.array([[0.5, 0.5], [0.5, 1.0]]), view, 480)
    np.testing.assert_allclose(px[0], [240.0, 240.0])
    # y up in the arena is up in the image: a smaller row.
    assert px[1, 1] == pytest.approx(240.0 - 0.5 * pixels_per_metre(view, 480))


# The observer as run --video adds it, in a fresh process: MuJoCo takes its GL backend from
# the environment when first imported, which this test process may have done already.
_RUN_VIDEO = """
import argparse, sys
from pathlib import Path
from masnet_mj.cli import video
args = argparse.Namespace(video=Path(sys.argv[1]), video_fps=10.0)
assert video.check_video_options(args)
from rrd_helpers import small_scenario
from masnet_mj.simulation import Simulation
sim = Simulation(small_scenario(duration=0.5))
writer = video.make_video_writer(args, sim)
sim.run(observers=[writer])
print(writer.close())
"""


@pytest.mark.parametrize("suffix", [".mp4", ".gif"])
def test_run_video_writes_one_frame_per_slot_at_the_frame_size(tmp_path: Path, suffix) -> None:
    path = tmp_path / f"run{suffix}"
    env = headless_env() | {"PYTHONPATH": f"{ROOT}{os.pathsep}{ROOT / 'tests'}"}
    done = subprocess.run(
        [sys.executable, "-c", _RUN_VIDEO, str(path)],
        cwd=ROOT, capture_output=True, text=True, timeout=300, env=env,
    )  # fmt: skip
    assert done.returncode == 0 and done.stdout.strip() == "None", done.stderr
    frames = iio.imread(path)
    # Ticks 0..25 at 50 Hz, a frame every 0.1 s of simulated time: slots 0..5.
    assert frames.shape[0] == 6 and frames.shape[1:3] == (480, 480)
    assert frames[-1].std() > 10


def test_video_of_a_rendered_recording_has_one_frame_per_recorded_frame(tmp_path: Path) -> None:
    rrd, out = tmp_path / "run.rrd", tmp_path / "out"
    done = masnet(
        "run", str(DYNAMIC), "--duration", "0.5", "--set", "sensors.grid=[20, 20]",
        "--out", str(out), "--rrd", str(rrd), "--rrd-hz", "10", "--render", env=headless_env(),
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    video = tmp_path / "run.mp4"
    done = masnet("video", str(rrd), "--out", str(video), env=headless_env())
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == f"wrote {video} (6 frames)"
    plain = iio.imread(video)
    assert plain.shape == (6, 480, 480, 3)
    # --field: the same frames with the recording's heat map blended under the overlay.
    tinted = tmp_path / "field.mp4"
    done = masnet("video", str(rrd), "--out", str(tinted), "--field", env=headless_env())
    assert done.returncode == 0, done.stderr
    field = iio.imread(tinted)
    assert field.shape == plain.shape
    centre = (slice(200, 280), slice(200, 280))  # mid-arena: the floor, under the gas
    assert np.abs(field[-1][centre].astype(int) - plain[-1][centre]).mean() > 20


def test_video_of_a_recording_without_frames_is_one_line(tmp_path: Path) -> None:
    from rrd_helpers import record_small

    rrd = tmp_path / "run.rrd"
    record_small(rrd, hz=10.0, duration=0.2)
    done = masnet("video", str(rrd), "--out", str(tmp_path / "v.mp4"), env=headless_env())
    assert done.returncode == 2
    assert (
        done.stderr.strip() == f"masnet-mj: {rrd}: holds no camera frames; record it with --render"
    )


def test_video_of_the_wrong_kind_is_one_line(tmp_path: Path) -> None:
    rrd = tmp_path / "run.rrd"
    rrd.write_bytes(b"")
    done = masnet("video", str(rrd), "--out", str(tmp_path / "v.avi"))
    assert done.returncode == 2
    assert (
        done.stderr.strip() == f"masnet-mj: {tmp_path / 'v.avi'}: a video must end in .mp4 or .gif"
    )


def test_a_recording_keeps_its_arena_size_for_the_video(tmp_path):
    from masnet_mj import recording
    from masnet_mj.recording.readback import read_layers
    from masnet_mj.scenario import load_scenario
    from masnet_mj.simulation import Simulation

    scenario = load_scenario(
        ROOT / "scenarios" / "paper-static-cvt.toml", ["arena.size=2"], duration=0.2
    )
    sim = Simulation(scenario)
    rrd = tmp_path / "run.rrd"
    recorder = recording.Recorder(sim.info, recording.open_stream(rrd=rrd), hz=10)
    sim.run(observers=[recorder])
    assert recorder.close() is None
    assert read_layers(rrd).arena_size == 2.0


def test_the_heat_map_underlay_puts_each_cell_under_its_floor_point() -> None:
    from masnet_mj.camera import arena_view
    from masnet_mj.video import FIELD_OPACITY, floor_pixels, heat_map_underlay

    size, arena = 480, 2.0
    view = arena_view(arena)
    heat_map = np.zeros((10, 10, 3), dtype=np.uint8)
    heat_map[8, 1] = (255, 0, 0)  # row 8: y in [1.6, 1.8] m; column 1: x in [0.2, 0.4] m
    colours, opacity = heat_map_underlay(heat_map, floor_pixels(view, size, arena), size, arena)
    (u, v), (u_low, v_low) = to_pixels(np.array([[0.3, 1.7], [0.3, 0.3]]), view, size)
    assert tuple(colours[int(v), int(u)]) == (255.0, 0.0, 0.0)  # high y: near the top
    assert tuple(colours[int(v_low), int(u_low)]) == (0.0, 0.0, 0.0)
    assert opacity[int(v), int(u)] == FIELD_OPACITY and opacity[2, 2] == 0.0  # off the arena


def test_a_recording_holds_the_heat_map_where_the_gas_is(tmp_path: Path) -> None:
    from masnet_mj import recording
    from masnet_mj.recording.readback import read_layers
    from masnet_mj.scenario import load_scenario
    from masnet_mj.simulation import Simulation

    scenario = load_scenario(
        ROOT / "scenarios" / "paper-static-cvt.toml",
        ["sources.positions=[[0.2, 0.8]]", "sensors.grid=[30, 30]"],
        duration=0.1,
    )
    sim = Simulation(scenario)
    rrd = tmp_path / "run.rrd"
    recorder = recording.Recorder(sim.info, recording.open_stream(rrd=rrd), hz=10)
    sim.run(observers=[recorder])
    assert recorder.close() is None
    layers = read_layers(rrd)
    assert layers.field and layers.field[0][1].shape == (100, 100, 3)
    image = layers.field[0][1].astype(int)
    # The brightest cell (viridis' yellow end: most red + green) is at the source.
    row, col = np.unravel_index(np.argmax(image[..., 0] + image[..., 1]), image.shape[:2])
    assert abs(row - 80) <= 2 and abs(col - 20) <= 2


def test_video_field_of_a_recording_without_the_field_is_one_line(
    tmp_path: Path, capsys, monkeypatch
) -> None:
    import io

    from PIL import Image

    from masnet_mj.cli import main
    from masnet_mj.recording import readback

    png = io.BytesIO()
    Image.new("RGB", (64, 64)).save(png, format="PNG")
    layers = readback.Layers(frames=[(0, png.getvalue())])
    monkeypatch.setattr(readback, "read_layers", lambda path: layers)
    rrd, out = tmp_path / "run.rrd", tmp_path / "v.gif"
    rrd.write_bytes(b"stand-in")
    assert main(["video", str(rrd), "--out", str(out), "--field"]) == 2
    assert capsys.readouterr().err == (
        f"masnet-mj: {rrd}: holds no gas field (arena/field) to draw with --field; record the "
        "run with masnet-mj run --rrd\n"
    )
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.rrd"]  # no video, no partial
    assert main(["video", str(rrd), "--out", str(out)]) == 0  # without --field: a video
