"""What a video frame carries: the time, a legend of the ring colours, robot ids, and on
request the gas density under the robots."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from matplotlib import colormaps
from rrd_helpers import small_scenario

from masnet_mj.cli import main
from masnet_mj.field import FieldSnapshot
from masnet_mj.video import (
    FIELD_OPACITY,
    ID_LIMIT,
    MODE_COLORS,
    VideoWriter,
    field_underlay,
    floor_pixels,
    from_pixels,
    overlay,
    pixels_per_metre,
    to_pixels,
)

VIEW = (0.5, 0.5, 1.45, 45.0)
SIZE = 480
GREY = np.full((SIZE, SIZE, 3), 128, dtype=np.uint8)


def _draw(robots: np.ndarray, **options) -> np.ndarray:
    pixels = to_pixels(robots, VIEW, SIZE)
    colours = [MODE_COLORS[k % 2] for k in range(len(robots))]
    return overlay(GREY.copy(), None, pixels, colours, 10.0, **options)


def _changed(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.any(a != b, axis=2)


def test_the_time_is_stamped_top_left_outside_the_arena():
    robots = np.array([[0.5, 0.5]])
    at_1, at_2, none = (_draw(robots, time=t) for t in (1.25, 37.5, None))
    changed = _changed(at_1, at_2)
    rows, cols = np.nonzero(changed)
    assert changed.any()
    # All of the difference in the margin above the arena's top wall (y = 1 m).
    top_wall = to_pixels(np.array([[0.0, 1.0]]), VIEW, SIZE)[0, 1]
    assert rows.max() < top_wall and cols.max() < SIZE / 2
    assert _changed(at_1, none).any()


def test_the_legend_shows_both_ring_colours_with_no_robot_of_either():
    frame = _draw(np.zeros((0, 2)))
    bottom = frame[int(0.9 * SIZE) :]
    for colour in MODE_COLORS:
        assert np.all(bottom == colour, axis=2).any(), colour
    assert not np.all(frame[: int(0.9 * SIZE)] == MODE_COLORS[1], axis=2).any()


def test_each_robot_has_its_id_up_to_the_limit():
    few = np.array([[0.3, 0.3], [0.7, 0.7]])
    assert _changed(_draw(few, ids=True), _draw(few, ids=False)).any()
    crowd = np.random.default_rng(0).uniform(0.1, 0.9, (ID_LIMIT + 1, 2))
    np.testing.assert_array_equal(_draw(crowd, ids=True), _draw(crowd, ids=False))


def test_pixels_and_floor_points_are_inverse():
    points = np.array([[0.0, 0.0], [0.25, 0.8], [1.0, 1.0]])
    np.testing.assert_allclose(from_pixels(to_pixels(points, VIEW, SIZE), VIEW, SIZE), points)


def test_the_underlay_blends_the_density_on_the_arena_only():
    field = FieldSnapshot(np.array([[0.3, 0.3]]), np.array([0.8]), np.array([10.0]))
    points, inside = floor_pixels(VIEW, SIZE, 1.0)
    phi = np.where(inside, field.sample(points), 0.0)
    colours, opacity = field_underlay(phi, inside, SIZE, peak=0.8)
    frame = _draw(np.zeros((0, 2)), underlay=(colours, opacity))
    source = to_pixels(np.array([[0.3, 0.3]]), VIEW, SIZE)[0].astype(int)
    u, v = source
    expected = (1 - FIELD_OPACITY) * 128 + FIELD_OPACITY * colours[v, u]
    np.testing.assert_allclose(frame[v, u], expected, atol=0.51)
    # The source is the scale's top (peak = its amplitude); nothing is drawn off the arena.
    top = 255 * np.array(colormaps["YlOrBr"](1.0)[:3])
    np.testing.assert_allclose(colours[v, u], top, atol=2.0)
    np.testing.assert_array_equal(frame[SIZE // 2, 2], GREY[SIZE // 2, 2])
    scale = pixels_per_metre(VIEW, SIZE)
    assert inside.sum() == pytest.approx(scale**2, rel=0.02)  # one square metre


def _video(path: Path, field: bool) -> np.ndarray:
    import imageio.v3 as iio

    from masnet_mj.simulation import Simulation

    sim = Simulation(small_scenario(duration=0.2))
    writer = VideoWriter(path, 10.0, sim.scenario.control.rate, lambda: GREY.copy(), VIEW, SIZE,
                         sim.info.hull_radius, sim.info.arena_size, field=field)  # fmt: skip
    sim.run(observers=[writer])
    # Until closed, nothing is under the user's name (the frames go to writer.partial).
    assert not path.exists()
    assert writer.close() is None
    assert path.exists() and not writer.partial.exists()
    return np.asarray(iio.imread(path, index=None))


def test_a_run_video_with_the_field_has_it_under_the_robots(tmp_path):
    pytest.importorskip("imageio")
    plain, underlaid = _video(tmp_path / "plain.gif", False), _video(tmp_path / "field.gif", True)
    assert plain.shape == underlaid.shape and plain.shape[0] == 3
    # The arena's middle, far from the start box: grey without the field, tinted with it.
    middle = to_pixels(np.array([[0.5, 0.5]]), VIEW, SIZE)[0].astype(int)
    u, v = middle
    assert np.ptp(plain[-1, v, u].astype(int)) <= 2
    assert np.ptp(underlaid[-1, v, u].astype(int)) > 20


def test_the_field_without_a_video_is_one_line_exit_2(tmp_path, capsys):
    code = main(["run", "paper-static-cvt", "--duration", "0.1", "--out", str(tmp_path / "r"),
                 "--video-field"])  # fmt: skip
    assert code == 2
    assert capsys.readouterr().err == (
        "masnet-mj: --video-field: draws into the --video frames; give --video FILE\n"
    )
    assert not (tmp_path / "r").exists()
