"""How the recording looks: colours, the heat map's colour map, radii and draw orders.

Plain numpy; the tables that apply these to entities are in :mod:`.static`.
"""

from __future__ import annotations

import numpy as np

#: Robot colour by mode: CVT (light blue), encroach (orange). Indexed by ``Targets.modes``.
#: Light enough that the labels, drawn in the robot's colour, read on the dark theme.
MODE_COLORS = np.array([[120, 180, 255], [255, 160, 40], [110, 110, 110]], dtype=np.uint8)
#: The display mode of a failed robot (after the policy's MODE_CVT 0 and MODE_ENCROACH 1).
MODE_FAILED = 2
#: Heat-map colour where phi < s0 (a sensor there reads 0).
BELOW_THRESHOLD_COLOR = np.array([96, 96, 96], dtype=np.uint8)
BOUNDARY_COLOR = (230, 230, 230)
# Light red: its labels stay readable on the viewer's dark theme and on the heat map's dark
# end (a saturated red on dark purple did not).
SOURCE_COLOR = (255, 110, 110)
TARGET_COLOR = (255, 255, 255)
#: Over a [network]: the segment from a cell's true centroid to the one its robot believes.
BELIEF_ERROR_COLOR = (230, 60, 60)
# Links are a layer to turn on (hidden in the default arena view); faint where shown, so the
# robots and cells stay in front. RGBA.
ETERNAL_LINK_COLOR = (240, 240, 240, 110)
TEMPORARY_LINK_COLOR = (255, 215, 0, 140)
#: The metric series: H1, H2, the workload spread, and min / mean / max of the workloads.
H1_COLOR = (90, 150, 255)
H2_COLOR = (255, 100, 80)
SPREAD_COLOR = (120, 210, 120)
SUMMARY_COLORS = [(150, 150, 150), (245, 245, 245), (150, 150, 150)]

# Viridis at five stops; the heat map interpolates between them.
_VIRIDIS = np.array(
    [[68, 1, 84], [59, 82, 139], [33, 145, 140], [94, 201, 98], [253, 231, 37]], dtype=float
)
# Twelve distinct hues (one per robot in the paper's set-up), repeated for larger teams.
_PALETTE = np.array(
    [
        [31, 119, 180],
        [255, 127, 14],
        [44, 160, 44],
        [214, 39, 40],
        [148, 103, 189],
        [140, 86, 75],
        [227, 119, 194],
        [127, 127, 127],
        [188, 189, 34],
        [23, 190, 207],
        [174, 199, 232],
        [255, 187, 120],
    ],
    dtype=np.uint8,
)

# Radii [m] of points and line widths (as radii), per entity below ``arena/``.
RADIUS_BOUNDARY = 0.003
RADIUS_SENSORS = 0.0022
RADIUS_SOURCES = 0.012
RADIUS_CENTROIDS = 0.006
RADIUS_TARGETS = 0.004
RADIUS_TARGET_SEGMENTS = 0.0015
RADIUS_TRAILS = 0.0015
RADIUS_CELLS = 0.0025
RADIUS_ETERNAL_LINKS = 0.002
RADIUS_TEMPORARY_LINKS = 0.0012

# Draw order, back to front.
Z_FIELD, Z_SENSORS, Z_CELLS, Z_LINKS, Z_TRAILS = -30.0, -20.0, -10.0, -5.0, 0.0
Z_SEGMENTS, Z_MARKS, Z_ROBOTS, Z_SOURCES = 5.0, 10.0, 20.0, 30.0


def robot_colors(n: int) -> np.ndarray:
    """One colour per robot, the same in every view. Shape (n, 3) uint8."""
    return _PALETTE[np.arange(n) % len(_PALETTE)]


def viridis_lut(levels: int) -> np.ndarray:
    """Viridis, interpolated linearly between its stops, at evenly spaced levels. (levels, 3)."""
    u = np.linspace(0.0, len(_VIRIDIS) - 1, levels)
    lo = np.minimum(u.astype(int), len(_VIRIDIS) - 2)
    frac = (u - lo)[:, None]
    return (_VIRIDIS[lo] * (1.0 - frac) + _VIRIDIS[lo + 1] * frac).round().astype(np.uint8)


# 256 levels: finer than the 8-bit colour channels, so the heat map shows no banding.
_HEAT_LUT = viridis_lut(256)


def heat_colors(values: np.ndarray, s0: float, vmax: float) -> np.ndarray:
    """Colour-map densities: viridis over [s0, vmax], grey below the threshold s0.

    Args:
        values: Densities phi. Any shape (...).
        s0: Detection threshold [density].
        vmax: Density mapped to the top of the colour map [density].

    Returns:
        RGB colours. Shape (..., 3) uint8.
    """
    # vmax <= s0 (a field nowhere above the threshold): a tiny span instead of a division by
    # zero; s0 itself then maps to the bottom colour and anything above it to the top.
    span = max(vmax - s0, 1e-12)
    top = len(_HEAT_LUT) - 1
    level = np.clip((values - s0) * (top / span) + 0.5, 0.0, top).astype(np.intp)
    rgb = _HEAT_LUT[level]
    rgb[values < s0] = BELOW_THRESHOLD_COLOR
    return rgb
