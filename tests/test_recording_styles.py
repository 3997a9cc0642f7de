"""Recording styles: the heat map's colour map and the robots' palette."""

from __future__ import annotations

import numpy as np

from masnet_mj import recording
from masnet_mj.recording.styles import viridis_lut


def test_heat_map_marks_readings_below_threshold() -> None:
    s0, vmax = 0.1, 0.6
    values = np.linspace(0.0, 0.7, 701)
    colors = recording.heat_colors(values, s0, vmax)
    grey = np.all(colors == recording.BELOW_THRESHOLD_COLOR, axis=-1)
    np.testing.assert_array_equal(grey, values < s0)
    # Above the threshold the map is one-to-one up to vmax: brightness rises monotonically.
    above = colors[(values >= s0) & (values <= vmax)].astype(int).sum(axis=1)
    assert np.all(np.diff(above) >= -2)  # viridis' luminance rises; rounding allows 2 levels
    assert above[-1] - above[0] > 300


def test_heat_map_of_a_field_nowhere_above_threshold_has_no_division_by_zero() -> None:
    lut = viridis_lut(256)
    colors = recording.heat_colors(np.array([0.05, 0.1, 0.2]), 0.1, 0.1)
    np.testing.assert_array_equal(colors, [recording.BELOW_THRESHOLD_COLOR, lut[0], lut[-1]])


def test_viridis_lut_ends_at_the_colour_map_stops() -> None:
    lut = viridis_lut(256)
    np.testing.assert_array_equal(lut[0], [68, 1, 84])
    np.testing.assert_array_equal(lut[-1], [253, 231, 37])


def test_robot_colours_are_distinct_for_twelve_and_repeat_beyond() -> None:
    colors = recording.robot_colors(13)
    assert len({tuple(c) for c in colors[:12]}) == 12
    np.testing.assert_array_equal(colors[12], colors[0])
