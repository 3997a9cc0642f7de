"""The grid assignment from the Voronoi ridges equals the brute-force rule, sensor for sensor."""

import numpy as np
import pytest

from masnet_mj.partition import PartitionTracker, nearest_robot_brute_force, partition
from masnet_mj.partition.raster import TOLERANCE, SensorGrid, grid_assignment
from masnet_mj.placement import grid_sensors
from masnet_mj.voronoi_ridges import RidgeMemo


def _assign(sensors: np.ndarray, robots: np.ndarray) -> np.ndarray | None:
    grid = SensorGrid.of(sensors)
    assert grid is not None
    extent = float(np.ptp(sensors, axis=0).max())
    done = grid_assignment(grid, robots, 2 * float(np.abs(sensors).max()) + 1, TOLERANCE * extent)
    return None if done is None else done[0]


def _layouts(rng: np.random.Generator, n: int, size: float) -> dict[str, np.ndarray]:
    side = int(np.ceil(np.sqrt(n)))
    lattice = np.stack(np.meshgrid(np.arange(side), np.arange(side)), -1).reshape(-1, 2)[:n] + 0.5
    lattice = lattice * size / side
    angle = rng.uniform(0, 2 * np.pi, n)
    return {
        "uniform": rng.uniform(0, size, (n, 2)),
        "packed in a corner": rng.uniform(0, size / 5, (n, 2)),
        "against a wall": np.column_stack([rng.uniform(0, size / 50, n), rng.uniform(0, size, n)]),
        "near a circle": size / 2
        + size
        / 3
        * (1 + rng.normal(0, 1e-3, (n, 1)))
        * np.column_stack([np.cos(angle), np.sin(angle)]),
        "jittered lattice": lattice + rng.normal(0, 1e-4 * size, (n, 2)),
        "two lines": np.column_stack(
            [
                np.r_[np.full(n // 2, 0.3 * size), np.full(n - n // 2, 0.7 * size)],
                rng.uniform(0, size, n),
            ]
        ),
    }


@pytest.mark.parametrize(("n", "grid", "size"), [(40, 60, 1.0), (100, 120, 3.0), (300, 200, 5.2)])
def test_equals_brute_force_on_hard_layouts(n, grid, size):
    rng = np.random.default_rng(n)
    sensors = grid_sensors(grid, grid, size)
    assigned = 0
    for name, robots in _layouts(rng, n, size).items():
        got = _assign(sensors, robots)
        if got is None:  # an unsound diagram: the caller decides otherwise
            continue
        assigned += 1
        np.testing.assert_array_equal(got, nearest_robot_brute_force(sensors, robots), name)
    assert assigned == 6


def test_exact_ties_go_to_the_lower_index():
    # Robots 0 and 1 a dyadic distance either side of a column of sensors, on a dyadic grid:
    # those sensors are exactly as far from both, and the brute-force rule gives them to 0.
    rng = np.random.default_rng(5)
    sensors = grid_sensors(64, 64)
    column = 32.5 / 64
    robots = np.vstack(
        [
            [[column - 0.25, column], [column + 0.25, column]],
            np.column_stack([rng.uniform(0, 1, 38), rng.choice([0.05, 0.95], 38)]),
        ]
    )
    got = _assign(sensors, robots)
    assert got is not None
    np.testing.assert_array_equal(got, nearest_robot_brute_force(sensors, robots))
    d2 = ((sensors[:, None, :] - robots[None, :, :]) ** 2).sum(axis=2)
    tied = (d2[:, 0] == d2[:, 1]) & (d2[:, 0] == d2.min(axis=1))
    assert tied.sum() >= 3 and (got[tied] == 0).all()


def test_rectangular_and_uneven_grids():
    rng = np.random.default_rng(2)
    xs = np.sort(rng.uniform(0, 2, 70))
    ys = np.sort(rng.uniform(0, 1, 45))
    gx, gy = np.meshgrid(xs, ys)
    sensors = np.column_stack([gx.ravel(), gy.ravel()])
    for robots in (rng.uniform(0, [2, 1], (50, 2)), rng.uniform(0, 0.3, (60, 2))):
        got = _assign(sensors, robots)
        assert got is not None
        np.testing.assert_array_equal(got, nearest_robot_brute_force(sensors, robots))


def test_degenerate_robots_are_left_to_the_caller():
    rng = np.random.default_rng(3)
    sensors = grid_sensors(40, 40)
    lattice = (np.stack(np.meshgrid(np.arange(7), np.arange(7)), -1).reshape(-1, 2) + 0.5) / 7
    coincident = rng.uniform(0, 1, (40, 2))
    coincident[7] = coincident[3]
    collinear = np.column_stack([np.linspace(0.1, 0.9, 40), np.full(40, 0.5)])
    for robots in (lattice, coincident, collinear):
        assert _assign(sensors, robots) is None


def test_grid_detection():
    sensors = grid_sensors(30, 20, 2.0)
    grid = SensorGrid.of(sensors)
    assert grid is not None and len(grid.xs) == 30 and len(grid.ys) == 20
    rng = np.random.default_rng(0)
    assert SensorGrid.of(sensors[rng.permutation(len(sensors))]) is None
    assert SensorGrid.of(rng.uniform(0, 1, (600, 2))) is None
    assert SensorGrid.of(sensors[:, ::-1]) is None  # column-major
    assert SensorGrid.of(sensors[:-1]) is None


def test_tracker_rasters_a_swarm_and_keeps_moments_exact():
    # 60 robots packed in a corner of a 4 m arena spread out; the tracker assigns from the
    # ridges at every tick, equal to the brute force, and its moments equal a fresh partition's.
    rng = np.random.default_rng(8)
    size = 4.0
    sensors = grid_sensors(150, 150, size)
    readings = np.maximum(0.0, np.cos(sensors[:, 0]) * np.sin(sensors[:, 1]))
    area = (size / 150) ** 2
    tracker = PartitionTracker(sensors, area, static_readings=readings, origin=(2.0, 2.0))
    robots = rng.uniform(0.1, 0.9, (60, 2))
    centre = np.array([0.05, 0.05])
    for tick in range(40):
        part = tracker.update(robots)
        assert tracker.last_rastered == (tick != 21)
        np.testing.assert_array_equal(part.assignment, nearest_robot_brute_force(sensors, robots))
        fresh = partition(sensors, readings, robots, area)
        np.testing.assert_allclose(part.masses, fresh.masses, rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(part.centroids, fresh.centroids, rtol=0, atol=1e-9)
        robots = np.clip(
            centre + (robots - centre) * 1.035 + rng.normal(0, 0.01, robots.shape),
            0.01,
            size - 0.01,
        )
        if tick == 20:  # a degenerate moment: two robots coincide, the certificates decide
            robots[1] = robots[0]
    assert tracker.assignment.flags.writeable is False


def test_tracker_falls_back_and_returns_to_the_ridges():
    sensors = grid_sensors(50, 50)
    rng = np.random.default_rng(4)
    tracker = PartitionTracker(sensors, 1 / 2500, static_readings=np.ones(2500))
    lattice = (np.stack(np.meshgrid(np.arange(6), np.arange(6)), -1).reshape(-1, 2) + 0.5) / 6
    sequence = [rng.uniform(0, 1, (36, 2)), lattice, lattice + 1e-4, rng.uniform(0, 1, (36, 2))]
    rastered = []
    for robots in sequence:
        np.testing.assert_array_equal(
            tracker.update(robots).assignment, nearest_robot_brute_force(sensors, robots)
        )
        rastered.append(tracker.last_rastered)
    assert rastered == [True, False, False, True]
    no_raster = PartitionTracker(sensors, 1 / 2500, static_readings=np.ones(2500), raster=False)
    no_raster.update(sequence[0])
    assert not no_raster.last_rastered


def test_tracker_reads_the_ridges_through_the_runs_memo():
    sensors = grid_sensors(50, 50)
    robots = np.random.default_rng(6).uniform(0, 1, (60, 2))
    memo = RidgeMemo()
    tracker = PartitionTracker(sensors, 1 / 2500, static_readings=np.ones(2500), ridge_memo=memo)
    plain = PartitionTracker(sensors, 1 / 2500, static_readings=np.ones(2500))
    got, expected = tracker.update(robots), plain.update(robots)
    assert tracker.last_rastered
    np.testing.assert_array_equal(got.assignment, expected.assignment)
    np.testing.assert_array_equal(got.centroids, expected.centroids)
    # The memo holds the tracker's ridges (for the disk of every sensor): a reader of the same
    # robots for a smaller disk, as the policy's diagram is, gets them without a new diagram.
    grid = SensorGrid.of(sensors)
    assert grid is not None
    assert memo.ridges(robots, 2.0) is memo.ridges(robots, grid.reach())
