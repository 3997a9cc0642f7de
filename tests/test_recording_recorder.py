"""The recorder: what a ``.rrd`` of a run holds, read back with Rerun's own reader.

One short recorded run of ``paper-dynamic-consensus`` through the command line is shared by
most tests; the logging-rate tests record small in-process runs.
"""

from __future__ import annotations

import csv
import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest
from rrd_helpers import (
    DYNAMIC,
    Recording,
    latest_at,
    masnet,
    record_small,
    rrd_verify,
    small_scenario,
)

from masnet_mj import recording
from masnet_mj.simulation import Simulation
from masnet_mj.voronoi import VoronoiDiagram

DURATION = 1.5  # [s] simulated: 75 control ticks, 31 logged frames at 20 Hz
HZ = 20.0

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
    assert "Points2D:positions" in rec.columns("/arena/sensors", static=True)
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
        assert any(n.endswith(":draw_order") for n in rec.columns(entity, static=True)), entity
        temporal = rec.columns(entity, static=False)
        assert not any(n.endswith((":draw_order", ":radii")) for n in temporal), entity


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
        assert np.all(gap < recording.TRAIL_STEP + 1e-6), gap.max()


def test_voronoi_cells_are_closed_polygons_inside_arena(recorded: dict) -> None:
    _, _, frames = recorded["recording"].rows("/arena/cells", "LineStrips2D:strips")
    n = recorded["summary"]["n_robots"]
    for cells in frames:
        assert len(cells) == n
        for strip in cells:
            strip = np.array(strip)
            np.testing.assert_array_equal(strip[0], strip[-1])
            assert np.all((strip >= 0.0) & (strip <= 1.0))


# --------------------------------------------------------------------------------------------
# In-process recordings of a small scenario.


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
    r, g, b = (int(c) for c in recording.MODE_COLORS[1])
    orange = (r << 24) | (g << 16) | (b << 8) | 0xFF  # Rerun packs colours as RGBA u32
    shown = [sum(c == orange for c in row) for row in latest_at(color_ticks, colors, robot_ticks)]
    ticks, counts = rec.scalars("/metrics/encroaching")
    np.testing.assert_array_equal(ticks, robot_ticks)
    np.testing.assert_array_equal(shown, counts[:, 0])
    assert len(np.unique(counts)) > 1


def test_recorder_rejects_logging_rate_that_is_not_positive_and_finite() -> None:
    from masnet_mj.simulation import Simulation

    info = Simulation(small_scenario()).info
    for hz in (0.0, -1.0, float("inf"), float("nan")):
        with pytest.raises(ValueError) as caught:
            recording.Recorder(info, recording.open_stream(), hz=hz)
        assert str(caught.value) == f"logging rate must be a positive number, got {hz}"


def test_empty_cells_have_no_outline_and_the_others_stay_closed(tmp_path: Path) -> None:
    # A policy's own cells may include empty ones (power-equitable's power cells): robot 0's
    # cell is replaced by an empty polygon on every tick.
    path = tmp_path / "empty.rrd"
    sim = Simulation(small_scenario(0.2))
    recorder = recording.Recorder(sim.info, recording.open_stream(rrd=path), hz=20.0)

    def with_an_empty_cell(state) -> None:  # type: ignore[no-untyped-def]
        cells = VoronoiDiagram(state.positions, state.arena_size).cells
        recorder(dataclasses.replace(state, policy_cells=[np.zeros((0, 2)), *cells[1:]]))

    sim.run(observers=[with_an_empty_cell])
    recorder.close()
    _, _, frames = Recording(path).rows("/arena/cells", "LineStrips2D:strips")
    assert frames
    for cells in frames:
        assert len(cells) == sim.info.n_robots - 1
        for strip in cells:
            strip = np.array(strip)
            assert len(strip) >= 4
            np.testing.assert_array_equal(strip[0], strip[-1])
