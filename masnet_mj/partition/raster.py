"""The nearest-robot assignment of a grid of sensors, read off the Voronoi ridges row by row.

With many robots packed in one corner of a large arena, almost every sensor is far from its
nearest robot and nearly as far from several others, so no certificate lasts a tick and a
KD-tree query of all the sensors (about 0.25 s for 10^6) is the cost of every tick. On a grid
the answer has far less information than that: along each row of sensors the cells follow one
another in runs, and a run ends where a Voronoi ridge crosses the row. :func:`raster_nearest`
finds those crossings from the ridges of the robots' bounded Voronoi diagram (tens of thousands
for 1000 robots, not 10^6 sensors), and fills the runs.

Why it equals the brute-force rule (argmin of the squared distance, lowest index on ties):

- On a row, the cell just right of a crossing of the ridge between robots a and b is that of
  the one further right (the bisector of a and b is not horizontal, or it would not cross);
  the cell of the row's first sensor is decided by the exact rule. Each run's cell is checked
  against the next crossing's left cell: a row whose chain of cells does not close, or that a
  ridge parallel to it touches, is decided by the exact rule whole.
- Every sensor within ``tolerance`` of a ridge (a band around it, however the ridge is
  inclined, ends included) is decided by the exact rule. Every other sensor is further than
  ``tolerance`` from every cell boundary, so rounding in qhull's vertices (about 1e-12 m for
  a 9 m arena, well below the default tolerance of 1e-6 of the arena) cannot put it in another
  cell than the one its run lies in.

The diagram must be sound: a ridge that qhull merged away would not be crossed. The caller
passes a diagram that is not near-degenerate (:attr:`~masnet_mj.voronoi_ridges.Ridges.sound`),
where the tests find the chain check and the bands catch everything. Plain numpy and scipy.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

import numpy as np

from masnet_mj.partition.nearest import nearest_two
from masnet_mj.voronoi_ridges import RidgeMemo, ridges

#: Sensors closer than this fraction of the arena's side to a ridge are decided by the exact
#: rule (about 10^6 times qhull's rounding of a vertex, and 10^-3 of a 1000 x 1000 grid's
#: spacing: about a hundred sensors per tick at 1000 robots).
TOLERANCE = 1e-6


class SensorGrid(NamedTuple):
    """Sensors on a rectilinear grid, row-major: sensor ``r * nx + c`` is at (xs[c], ys[r]).

    Attributes:
        xs: Column coordinates, increasing. Shape (nx,) [m].
        ys: Row coordinates, increasing. Shape (ny,) [m].
    """

    xs: np.ndarray
    ys: np.ndarray

    @classmethod
    def of(cls, sensors: np.ndarray) -> SensorGrid | None:
        """The grid the sensors lie on, or None if they are not on one (exactly).

        Args:
            sensors: Sensor positions. Shape (m, 2) [m].
        """
        sensors = np.asarray(sensors, dtype=float)
        if len(sensors) < 4:
            return None
        nx = int(np.argmax(sensors[:, 1] != sensors[0, 1])) or len(sensors)
        if nx < 2 or len(sensors) % nx:
            return None
        xs, ys = sensors[:nx, 0], sensors[::nx, 1]
        rows = sensors.reshape(-1, nx, 2)
        if not (
            len(ys) >= 2
            and np.all(np.diff(xs) > 0)
            and np.all(np.diff(ys) > 0)
            and np.array_equal(rows[:, :, 0], np.broadcast_to(xs, rows.shape[:2]))
            and np.array_equal(rows[:, :, 1], np.broadcast_to(ys[:, None], rows.shape[:2]))
        ):
            return None
        return cls(xs.copy(), ys.copy())

    def reach(self) -> float:
        """Radius about the origin of a disk holding every sensor, twice over [m]."""
        return 2.0 * float(np.hypot(np.abs(self.xs).max(), np.abs(self.ys).max()))

    def tolerance(self) -> float:
        """:data:`TOLERANCE` of the grid's larger side: the raster's band about a ridge [m]."""
        return TOLERANCE * max(float(self.xs[-1] - self.xs[0]), float(self.ys[-1] - self.ys[0]))


def grid_assignment(
    grid: SensorGrid,
    robots: np.ndarray,
    reach: float,
    tolerance: float,
    *,
    memo: RidgeMemo | None = None,
) -> tuple[np.ndarray, int] | None:
    """:func:`raster_nearest` from the robots' own diagram
    (:func:`~masnet_mj.voronoi_ridges.ridges`), or None if qhull cannot build it (coincident or
    collinear robots) or it is near-degenerate.

    Args:
        grid: The sensors.
        robots: Robot positions, at least 3. Shape (n, 2) [m].
        reach: Radius about the origin of a disk holding every sensor [m].
        tolerance: As for :func:`raster_nearest` [m].
        memo: The run's memo of the robots' ridges, which the tick's policy reads again
            (:class:`~masnet_mj.voronoi_ridges.RidgeMemo`); None: computed here.
    """
    try:
        diagram = ridges(robots, reach) if memo is None else memo.ridges(robots, reach)
    except ValueError:
        return None
    if not diagram.sound:
        return None
    exact = _nearest_rule(robots)
    return raster_nearest(grid, robots, diagram.pairs, diagram.ends, tolerance, exact)


def raster_nearest(
    grid: SensorGrid,
    robots: np.ndarray,
    pairs: np.ndarray,
    ends: np.ndarray,
    tolerance: float,
    exact: Callable[[np.ndarray, np.ndarray], np.ndarray],
) -> tuple[np.ndarray, int]:
    """Each sensor's robot by the rule ``exact`` (nearest or power-nearest), off the ridges.

    The same reading works for any diagram whose ridge between robots a and b is a segment of
    a line perpendicular to p_b - p_a, with b's side the one p_b - p_a points to: a power
    diagram's too (:mod:`~masnet_mj.partition.power_ridges`), with ``exact`` its own rule.

    Args:
        grid: The sensors.
        robots: Robot positions. Shape (n, 2) [m].
        pairs: The two robots of each ridge. Shape (k, 2) int.
        ends: The ridges' end points. Shape (k, 2, 2) [m]: ridge, end, (x, y).
        tolerance: Sensors nearer than this to a ridge are decided by the exact rule [m].
        exact: The exact rule: the robot of sensors (x, y), shapes (s,) [m], as (s,) int.

    Returns:
        Robot index per sensor, shape (nx * ny,) int; and how many sensors the exact rule
        decided.
    """
    xs, ys = grid.xs, grid.ys
    nx, ny = len(xs), len(ys)
    (x1, y1), (x2, y2) = ends[:, 0].T, ends[:, 1].T
    flat = y1 == y2
    with np.errstate(divide="ignore", invalid="ignore"):  # a flat ridge crosses no row
        slope = (x2 - x1) / (y2 - y1)
    # Over a strip of rows |y' - y| <= tolerance a ridge spans tolerance |slope| in x, so a
    # sensor of a row within tolerance of it is within this much of the crossing in x.
    half = tolerance * (1.0 + np.where(flat, 0.0, np.abs(slope)))
    row, ridge = _ridge_rows(ys, np.minimum(y1, y2), np.maximum(y1, y2), ~flat)
    x = x1[ridge] + (ys[row] - y1[ridge]) * slope[ridge]
    column = np.searchsorted(xs, x, side="right")  # the first sensor right of the crossing
    near = [
        _near_crossings(xs, row, x, column, half[ridge]),
        _near_ends(grid, ends, half, tolerance),
        _near_flat(grid, ends[flat], tolerance),
        np.arange(ny) * nx,  # each row's first sensor: where its chain of cells starts
    ]
    # The sensors near a ridge, and the first of each row, by the exact rule.
    sensors = np.unique(np.concatenate(near))
    decided = exact(xs[sensors % nx], ys[sensors // nx])
    first = decided[np.searchsorted(sensors, np.arange(ny) * nx)]
    row, left, right, column = _sorted_crossings(xs, robots, pairs, row, ridge, x, column)
    bad_rows = np.zeros(ny, dtype=bool)
    labels, starts = _runs(row, left, right, column, first, nx, bad_rows)
    assignment = np.repeat(labels, np.diff(np.append(starts, nx * ny)))
    assignment[sensors] = decided
    # A row whose chain of cells does not close: the exact rule, the whole row.
    rows = bad_rows.nonzero()[0]
    if len(rows):
        whole = (rows[:, None] * nx + np.arange(nx)).ravel()
        assignment[whole] = exact(xs[whole % nx], ys[whole // nx])
        return assignment, len(np.union1d(sensors, whole))
    return assignment, len(sensors)


def _sorted_crossings(
    xs: np.ndarray,
    robots: np.ndarray,
    pairs: np.ndarray,
    row: np.ndarray,
    ridge: np.ndarray,
    x: np.ndarray,
    column: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The crossings between each row's first and last sensor (only they start a run; the
    ridges are cut outside the square), by row then x: row, left and right cell, column."""
    keep = ((x > xs[0]) & (x < xs[-1])).nonzero()[0]
    row, ridge, x, column = row[keep], ridge[keep], x[keep], column[keep]
    a, b = pairs[ridge, 0], pairs[ridge, 1]
    a_left = robots[a, 0] < robots[b, 0]  # not equal: the ridge would be flat
    left, right = np.where(a_left, a, b), np.where(a_left, b, a)
    # x lies within (xs[0], xs[-1]), so this key orders rows first; crossings nearer each
    # other than its rounding have the sensors between them decided exactly anyway.
    order = np.argsort(row * (2.0 * (xs[-1] - xs[0]) + 1.0) + (x - xs[0]))
    return row[order], left[order], right[order], column[order]


def _ridge_rows(
    ys: np.ndarray, ylo: np.ndarray, yhi: np.ndarray, crossing: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Every (row, ridge) with ``ylo <= y <= yhi`` for the ridges marked ``crossing``: shape
    (e,) int each, ridges in order."""
    lo = np.searchsorted(ys, ylo, side="left")
    count = np.where(crossing, np.searchsorted(ys, yhi, side="right") - lo, 0)
    return _expand(lo, count), np.repeat(np.arange(len(ylo)), count)


def _expand(lo: np.ndarray, count: np.ndarray) -> np.ndarray:
    """lo[0], lo[0] + 1, ..., lo[0] + count[0] - 1, lo[1], ...: shape (count.sum(),) int."""
    index = np.repeat(np.arange(len(lo)), count)
    offset = np.cumsum(count) - count
    return lo[index] + np.arange(len(index)) - offset[index]


def _near_crossings(
    xs: np.ndarray, row: np.ndarray, x: np.ndarray, column: np.ndarray, half: np.ndarray
) -> np.ndarray:
    """Flat indices of the sensors within ``half`` of each crossing along its row."""
    nx = len(xs)
    right_near = (column < nx) & (xs[np.minimum(column, nx - 1)] - x <= half)
    left_near = (column > 0) & (x - xs[np.maximum(column - 1, 0)] <= half)
    near = (right_near | left_near).nonzero()[0]  # most crossings have no sensor this near
    lo = np.searchsorted(xs, x[near] - half[near], side="left")
    count = np.searchsorted(xs, x[near] + half[near], side="right") - lo
    return np.repeat(row[near], count) * nx + _expand(lo, count)


def _boxes(
    grid: SensorGrid, x_lo: np.ndarray, x_hi: np.ndarray, y_lo: np.ndarray, y_hi: np.ndarray
) -> np.ndarray:
    """Flat indices of the sensors inside each box [x_lo, x_hi] x [y_lo, y_hi]."""
    xs, ys = grid.xs, grid.ys
    r0 = np.searchsorted(ys, y_lo, side="left")
    rows = np.searchsorted(ys, y_hi, side="right") - r0
    some = (rows > 0).nonzero()[0]  # few boxes reach a row
    r0, rows = r0[some], rows[some]
    c0 = np.searchsorted(xs, x_lo[some], side="left")
    columns = np.maximum(np.searchsorted(xs, x_hi[some], side="right") - c0, 0)
    box = np.repeat(np.arange(len(some)), rows)
    row = _expand(r0, rows)
    return np.repeat(row, columns[box]) * len(xs) + _expand(np.repeat(c0, rows), columns[box])


def _near_ends(
    grid: SensorGrid, ends: np.ndarray, half: np.ndarray, tolerance: float
) -> np.ndarray:
    """Sensors within ``tolerance`` of the part of a ridge near its ends that a row's strip
    may cut without the row crossing the ridge (the end within ``tolerance`` of the row)."""
    x, y = ends[:, :, 0].ravel(), ends[:, :, 1].ravel()
    h = np.repeat(half, 2)
    return _boxes(grid, x - h, x + h, y - tolerance, y + tolerance)


def _near_flat(grid: SensorGrid, ends: np.ndarray, tolerance: float) -> np.ndarray:
    """Sensors within ``tolerance`` of a flat ridge, which crosses no row."""
    x_lo, x_hi = ends[:, :, 0].min(axis=1), ends[:, :, 0].max(axis=1)
    y = ends[:, 0, 1]
    return _boxes(grid, x_lo - tolerance, x_hi + tolerance, y - tolerance, y + tolerance)


def _runs(
    row: np.ndarray,
    left: np.ndarray,
    right: np.ndarray,
    column: np.ndarray,
    first: np.ndarray,
    nx: int,
    bad_rows: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """The runs of every row: the cell and the flat index of the first sensor of each run.

    A row starts with the cell ``first`` of its first sensor; each crossing (sorted by row,
    then x, all between the row's first and last sensor) starts a run of its right cell at
    ``column``, the first sensor right of it. A crossing whose left cell is not the run before
    it marks its row in ``bad_rows``.

    Returns:
        Cells and starts, starts non-decreasing. Shape (ny + e,) each.
    """
    ny = len(first)
    opens_row = np.ones(len(row), dtype=bool)
    opens_row[1:] = row[1:] != row[:-1]
    before = np.empty_like(left)
    before[opens_row] = first[row[opens_row]]
    before[1:][~opens_row[1:]] = right[:-1][~opens_row[1:]]
    bad_rows[row[before != left]] = True
    # Merged in (row, x) order, each row's start before its crossings: row r's start goes
    # after the crossings of the rows before it and the r row starts before it.
    rows = np.arange(ny)
    at_row = rows + np.searchsorted(row, rows, side="left")
    at_crossing = np.arange(len(row)) + row + 1
    labels = np.empty(ny + len(row), dtype=np.intp)
    starts = np.empty(ny + len(row), dtype=np.intp)
    labels[at_row], labels[at_crossing] = first, right
    starts[at_row], starts[at_crossing] = rows * nx, row * nx + column
    return labels, starts


def _nearest_rule(robots: np.ndarray) -> Callable[[np.ndarray, np.ndarray], np.ndarray]:
    """The brute-force rule's robot for sensors (x, y) (``nearest_two``'s kernels equal it)."""
    return lambda sx, sy: nearest_two(sx, sy, robots)[0]
