"""Rerun recording: what a ``.rrd`` holds, read back with Rerun's own reader, and the CLI around it.

One short recorded run of ``paper-dynamic-consensus`` through the command line is shared by
most tests; the logging-rate and rendering tests record small in-process runs.
"""

from __future__ import annotations

import csv
import ctypes.util
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pyarrow as pa
import pytest
from rerun.chunk import RrdReader

from masnet_mj import record
from masnet_mj.scenario import load_scenario

ROOT = Path(__file__).resolve().parent.parent
DYNAMIC = ROOT / "scenarios" / "paper-dynamic-consensus.toml"
DURATION = 1.5  # [s] simulated: 75 control ticks, 31 logged frames at 20 Hz
HZ = 20.0
MASNET = (sys.executable, "-m", "masnet_mj")

ENTITIES = (
    "/arena",
    "/arena/boundary",
    "/arena/field",
    "/arena/sensors",
    "/arena/sources",
    "/arena/robots",
    "/arena/trails",
    "/arena/centroids",
    "/arena/targets",
    "/arena/target_segments",
    "/arena/cells",
    "/arena/links/eternal",
    "/arena/links/temporary",
    "/network/eternal",
    "/scenario",
    "/metrics/h1",
    "/metrics/h2",
    "/metrics/mean_centroid_distance",
    "/metrics/encroaching",
    "/metrics/workloads",
)
STATIC_ONLY = ("/arena", "/arena/boundary", "/network/eternal", "/scenario")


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


@pytest.fixture(scope="module")
def recorded(tmp_path_factory: pytest.TempPathFactory) -> dict:
    """One short run through the command line with --rrd."""
    out = tmp_path_factory.mktemp("recorded")
    rrd = out / "rec" / "run.rrd"
    done = masnet(
        "run", str(DYNAMIC), "--duration", str(DURATION), "--out", str(out), "--rrd", str(rrd)
    )
    assert done.returncode == 0, done.stderr
    with open(out / "metrics.csv", newline="") as handle:
        rows = list(csv.DictReader(handle))
    return {
        "rrd": rrd,
        "summary": json.loads((out / "summary.json").read_text()),
        "metrics": rows,
        "recording": Recording(rrd),
        "stdout": done.stdout,
    }


def test_rrd_verify_accepts_recording_of_short_run(recorded: dict) -> None:
    done = rrd_verify(recorded["rrd"])
    assert done.returncode == 0, done.stdout + done.stderr


def test_recording_holds_every_entity(recorded: dict) -> None:
    rec: Recording = recorded["recording"]
    missing = set(ENTITIES) - rec.entities
    assert not missing, f"missing entities: {sorted(missing)}"
    for entity in STATIC_ONLY:
        assert entity in rec.static and entity not in rec.temporal, entity
    # The sensors' positions are logged once; only their robot (class id) changes per frame.
    static_sensor_columns = {n for b in rec.static["/arena/sensors"] for n in b.schema.names}
    assert "Points2D:positions" in static_sensor_columns
    ticks, _, _ = rec.rows("/arena/sensors", "Points2D:positions")
    assert len(ticks) == 0


def test_scenario_document_is_the_scenario_file_with_overrides(recorded: dict) -> None:
    batch = recorded["recording"].static["/scenario"][0]
    text = batch.column("TextDocument:text")[0].as_py()[0]
    assert text.startswith(DYNAMIC.read_text(encoding="utf-8"))
    assert f"--duration {DURATION}" in text


def test_robot_positions_have_one_row_per_logged_tick(recorded: dict) -> None:
    rec: Recording = recorded["recording"]
    ticks, times, positions = rec.rows("/arena/robots", "Points2D:positions")
    rate = 50.0
    assert len(np.unique(ticks)) == len(ticks), "a tick was logged twice"
    assert len(ticks) == round(DURATION * HZ) + 1
    assert ticks[0] == 0 and ticks[-1] == round(DURATION * rate)
    # Both timelines agree: sim_time is tick / control rate.
    np.testing.assert_array_equal(times, np.round(ticks / rate * 1e9).astype(np.int64))
    # The logging rate, not the control rate, spaces the frames (to within one control tick).
    gaps = np.diff(ticks) / rate
    assert np.all(np.abs(gaps - 1.0 / HZ) <= 1.0 / rate + 1e-12)
    assert all(len(p) == recorded["summary"]["n_robots"] for p in positions)


def test_last_logged_positions_equal_summary_positions_final(recorded: dict) -> None:
    _, _, positions = recorded["recording"].rows("/arena/robots", "Points2D:positions")
    final = np.array(recorded["summary"]["positions_final"], dtype=np.float32)  # Rerun's f32
    np.testing.assert_array_equal(np.array(positions[-1], dtype=np.float32), final)


def test_h1_h2_series_equal_metrics_csv_at_logged_times(recorded: dict) -> None:
    rec: Recording = recorded["recording"]
    metrics = recorded["metrics"]  # one row per control tick: row k is tick k
    robot_ticks, _, _ = rec.rows("/arena/robots", "Points2D:positions")
    for name in ("h1", "h2", "mean_centroid_distance"):
        ticks, values = rec.scalars(f"/metrics/{name}")
        np.testing.assert_array_equal(ticks, robot_ticks)
        expected = np.array([float(metrics[k][name]) for k in ticks])
        np.testing.assert_array_equal(values[:, 0], expected)
    ticks, workloads = rec.scalars("/metrics/workloads")
    n = recorded["summary"]["n_robots"]
    expected = np.array([[float(metrics[k][f"workload_{i:02d}"]) for i in range(n)] for k in ticks])
    np.testing.assert_array_equal(workloads, expected)


def test_encroaching_count_stays_within_team_size(recorded: dict) -> None:
    _, counts = recorded["recording"].scalars("/metrics/encroaching")
    n = recorded["summary"]["n_robots"]
    assert np.all((counts >= 0) & (counts <= n)) and np.all(counts == np.round(counts))


def latest_at(ticks: np.ndarray, rows: list, at: np.ndarray) -> list:
    """The latest of rows (logged at ticks, sorted) at or before each tick of at."""
    index = np.searchsorted(ticks, at, side="right") - 1
    assert np.all(index >= 0), "no row at the start"
    return [rows[i] for i in index]


def test_sensor_classes_are_nearest_robot_at_every_logged_tick(recorded: dict) -> None:
    rec: Recording = recorded["recording"]
    robot_ticks, _, positions = rec.rows("/arena/robots", "Points2D:positions")
    class_ticks, _, class_ids = rec.rows("/arena/sensors", "Points2D:class_ids")
    (sensors,) = [
        np.array(batch.column("Points2D:positions")[0].as_py())
        for batch in rec.static["/arena/sensors"]
        if "Points2D:positions" in batch.schema.names
    ]
    assert class_ticks[0] == 0
    for robots, ids in zip(positions, latest_at(class_ticks, class_ids, robot_ticks), strict=True):
        d2 = ((sensors[:, None, :] - np.array(robots)[None, :, :]) ** 2).sum(axis=2)
        nearest = np.argmin(d2, axis=1)
        two = np.sort(d2, axis=1)[:, :2]
        # Rerun stores f32 positions: where two robots are within rounding of a sensor, the
        # simulation's (f64) choice cannot be re-derived here.
        clear = two[:, 1] - two[:, 0] > 1e-6
        np.testing.assert_array_equal(np.array(ids)[clear], nearest[clear])


def test_styling_is_logged_once_and_frames_carry_only_what_moves(recorded: dict) -> None:
    rec: Recording = recorded["recording"]
    for entity in ("/arena/robots", "/arena/centroids", "/arena/cells", "/arena/trails"):
        static_columns = {n for b in rec.static[entity] for n in b.schema.names}
        assert any(n.endswith(":draw_order") for n in static_columns), entity
        temporal_columns = {n for b in rec.temporal[entity] for n in b.schema.names}
        assert not any(n.endswith((":draw_order", ":radii")) for n in temporal_columns), entity


def test_trails_start_at_the_start_and_end_under_the_robot(recorded: dict) -> None:
    rec: Recording = recorded["recording"]
    robot_ticks, _, positions = rec.rows("/arena/robots", "Points2D:positions")
    trail_ticks, _, trails = rec.rows("/arena/trails", "LineStrips2D:strips")
    start = np.array(positions[0])
    for strip, p0 in zip(trails[-1], start, strict=True):
        np.testing.assert_array_equal(np.array(strip[0], dtype=np.float32), p0)
    for robots, strips in zip(positions, latest_at(trail_ticks, trails, robot_ticks), strict=True):
        ends = np.array([strip[-1] for strip in strips])
        gap = np.linalg.norm(ends - np.array(robots), axis=1)
        assert np.all(gap < record.TRAIL_STEP + 1e-6), gap.max()


def test_voronoi_cells_are_closed_polygons_inside_arena(recorded: dict) -> None:
    _, _, frames = recorded["recording"].rows("/arena/cells", "LineStrips2D:strips")
    n = recorded["summary"]["n_robots"]
    for cells in frames:
        assert len(cells) == n
        for strip in cells:
            strip = np.array(strip)
            np.testing.assert_array_equal(strip[0], strip[-1])
            assert np.all((strip >= 0.0) & (strip <= 1.0))


def test_unwritable_rrd_path_is_one_line_error_before_run(tmp_path: Path) -> None:
    blocker = tmp_path / "not_a_folder"
    blocker.write_text("a file where the recording's folder should be\n")
    out = tmp_path / "out"
    done = masnet(
        "run", str(DYNAMIC), "--duration", "0.1", "--out", str(out), "--rrd", str(blocker / "r.rrd")
    )
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and "r.rrd" in lines[0] and "is not a folder" in lines[0], done.stderr
    assert not out.exists(), "the run started"


def test_render_without_recording_is_rejected() -> None:
    done = masnet("run", str(DYNAMIC), "--duration", "0.1", "--render")
    assert done.returncode == 2
    assert done.stderr.strip() == "masnet-mj: --render: needs --rrd FILE or --spawn"


def test_view_of_missing_file_is_one_line_error(tmp_path: Path) -> None:
    done = masnet("view", str(tmp_path / "nothing.rrd"))
    assert done.returncode == 2
    assert done.stderr.strip() == f"masnet-mj: {tmp_path / 'nothing.rrd'}: no such recording"


def test_view_opens_recording_in_rerun_viewer(tmp_path: Path, monkeypatch) -> None:
    from masnet_mj import cli

    rrd = tmp_path / "run.rrd"
    rrd.write_bytes(b"")
    launched: list[list[str]] = []
    monkeypatch.setattr(cli.subprocess, "call", lambda argv: launched.append(argv) or 0)
    assert cli.main(["view", str(rrd)]) == 0
    assert launched == [[sys.executable, "-m", "rerun_cli", str(rrd)]]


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
        # The static part is ~40 kB; past 150 kB the loop has logged frames.
        deadline = time.monotonic() + 120
        while not (rrd.exists() and rrd.stat().st_size > 150_000):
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


# --------------------------------------------------------------------------------------------
# In-process recordings of a small scenario.


def small_scenario(duration: float = 1.0):
    return load_scenario(DYNAMIC, ["sensors.grid=[30, 30]"], duration=duration)


def record_small(path: Path, hz: float, frames=None, duration: float = 1.0) -> None:
    from masnet_mj.simulation import Simulation

    sim = Simulation(small_scenario(duration))
    recorder = record.Recorder(sim.info, record.open_stream(rrd=path), hz=hz, frames=frames)
    sim.run(observers=[recorder])
    recorder.close()


@pytest.mark.parametrize(("hz", "frames"), [(10.0, 11), (20.0, 21), (50.0, 51), (200.0, 51)])
def test_logging_rate_sets_frame_count_independent_of_control_rate(
    tmp_path: Path, hz: float, frames: int
) -> None:
    record_small(tmp_path / "run.rrd", hz)
    ticks, _, _ = Recording(tmp_path / "run.rrd").rows("/arena/robots", "Points2D:positions")
    assert len(ticks) == frames  # 1 s at 50 Hz control: at most one frame per tick


def test_robot_colours_show_the_encroaching_count_at_every_logged_tick(tmp_path: Path) -> None:
    # The mode colours are logged only when a mode changes: the latest ones at each frame must
    # still colour as many robots orange as the encroaching series counts. 6 s is long enough
    # here for robots to leave encroach mode.
    record_small(tmp_path / "run.rrd", HZ, duration=6.0)
    rec = Recording(tmp_path / "run.rrd")
    robot_ticks, _, _ = rec.rows("/arena/robots", "Points2D:positions")
    color_ticks, _, colors = rec.rows("/arena/robots", "Points2D:colors")
    assert color_ticks[0] == 0 and 1 < len(color_ticks) < len(robot_ticks)
    r, g, b = (int(c) for c in record.MODE_COLORS[1])
    orange = (r << 24) | (g << 16) | (b << 8) | 0xFF  # Rerun packs colours as RGBA u32
    shown = [sum(c == orange for c in row) for row in latest_at(color_ticks, colors, robot_ticks)]
    ticks, counts = rec.scalars("/metrics/encroaching")
    np.testing.assert_array_equal(ticks, robot_ticks)
    np.testing.assert_array_equal(shown, counts[:, 0])
    assert len(np.unique(counts)) > 1


def test_logging_rate_must_be_positive(tmp_path: Path) -> None:
    done = masnet("run", str(DYNAMIC), "--rrd", str(tmp_path / "r.rrd"), "--rrd-hz", "0")
    assert done.returncode == 2
    assert done.stderr.strip() == "masnet-mj: --rrd-hz: must be a positive number of Hz, got 0.0"


def test_heat_map_marks_readings_below_threshold() -> None:
    s0, vmax = 0.1, 0.6
    values = np.linspace(0.0, 0.7, 701)
    colors = record.heat_colors(values, s0, vmax)
    grey = np.all(colors == record.BELOW_THRESHOLD_COLOR, axis=-1)
    np.testing.assert_array_equal(grey, values < s0)
    # Above the threshold the map is one-to-one up to vmax: brightness rises monotonically.
    above = colors[(values >= s0) & (values <= vmax)].astype(int).sum(axis=1)
    assert np.all(np.diff(above) >= -2)  # viridis' luminance rises; rounding allows 2 levels
    assert above[-1] - above[0] > 300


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
    import io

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
