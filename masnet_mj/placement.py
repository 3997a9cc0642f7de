"""Where things start: sensor layouts and the robots' initial positions. Plain numpy."""

from __future__ import annotations

import numpy as np

from masnet_mj.exceptions import MasnetError


def grid_cell_centres(nx: int, ny: int, size: float = 1.0) -> np.ndarray:
    """The centres of nx x ny equal cells of the square arena [0, size]^2.

    Point r * nx + c is the centre of column c and row r, at ((c + 0.5) size / nx,
    (r + 0.5) size / ny): reshaped to (ny, nx), row 0 lies along y ~ 0.

    Args:
        nx: Cells along x.
        ny: Cells along y.
        size: Side of the arena [m].

    Returns:
        Row-major (x varies fastest). Shape (nx * ny, 2) [m].
    """
    xs = (np.arange(nx) + 0.5) * (size / nx)
    ys = (np.arange(ny) + 0.5) * (size / ny)
    gx, gy = np.meshgrid(xs, ys)
    return np.column_stack([gx.ravel(), gy.ravel()])


def grid_sensors(nx: int, ny: int, size: float = 1.0) -> np.ndarray:
    """A regular grid of sensors at the centres of nx x ny equal cells of the arena.

    Returns:
        Sensor positions, as :func:`grid_cell_centres`. Shape (nx * ny, 2) [m].
    """
    return grid_cell_centres(nx, ny, size)


def random_sensors(count: int, rng: np.random.Generator, size: float = 1.0) -> np.ndarray:
    """A uniform random scatter of sensors over the arena.

    Returns:
        Sensor positions. Shape (count, 2) [m].
    """
    return rng.uniform(0.0, size, size=(count, 2))


def random_start(
    count: int,
    low: tuple[float, float],
    high: tuple[float, float],
    min_separation: float,
    rng: np.random.Generator,
    restarts: int = 200,
    tries_per_robot: int = 2000,
) -> np.ndarray:
    """Robots placed uniformly in a box, at least min_separation apart.

    Random sequential placement can jam before all robots fit; a jammed attempt starts over, so
    a dense but feasible start still succeeds. The same rng state gives the same start.

    Args:
        count: Number of robots.
        low: Lower corner of the box for the hull centres [m].
        high: Upper corner [m].
        min_separation: Smallest centre distance [m].
        rng: Generator.

    Returns:
        Shape (count, 2) [m].
    """
    for _ in range(restarts):
        points = np.empty((count, 2))
        placed = 0
        for _ in range(count * tries_per_robot):
            p = rng.uniform(low, high)
            if placed == 0 or np.min(np.hypot(*(points[:placed] - p).T)) >= min_separation:
                points[placed] = p
                placed += 1
                if placed == count:
                    return points
    raise MasnetError(
        f"could not place {count} robots {min_separation} m apart in the start box "
        f"after {restarts} attempts"
    )
