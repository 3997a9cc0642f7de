"""The fast nearest-robot kernels equal the brute-force rule exactly, ties included."""

import numpy as np
import pytest

from masnet_mj.partition import PartitionTracker, nearest_robot, nearest_robot_brute_force
from masnet_mj.placement import grid_sensors

# Robot counts on both sides of the brute-force / KD-tree switch (32), and one robot.
ROBOT_COUNTS = (1, 2, 12, 32, 33, 100)


@pytest.mark.parametrize("n", ROBOT_COUNTS)
def test_nearest_robot_equals_brute_force_on_random_cases(n):
    rng = np.random.default_rng(n)
    for count in (1, 500, 9000):  # 9000: more than one block of the brute force
        sensors = rng.uniform(0, 1, (count, 2))
        robots = rng.uniform(0, 1, (n, 2))
        np.testing.assert_array_equal(
            nearest_robot(sensors, robots), nearest_robot_brute_force(sensors, robots)
        )


def test_tie_between_two_robots_goes_to_the_lower_index():
    # Dyadic coordinates: both squared distances are exactly 0.0625 in floating point.
    sensors = np.array([[0.5, 0.5], [0.5, 0.25], [0.5, 0.875]])
    for robots in (np.array([[0.25, 0.5], [0.75, 0.5]]), np.array([[0.75, 0.5], [0.25, 0.5]])):
        np.testing.assert_array_equal(nearest_robot(sensors, robots), [0, 0, 0])


@pytest.mark.parametrize("extra", [0, 40])  # 40 far robots push it onto the KD-tree path
@pytest.mark.parametrize("ways", [3, 4])
def test_tie_among_three_or_four_robots_goes_to_the_lowest_index(extra, ways):
    # Robots on a circle of radius 0.25 around the sensor, dyadic: the distances tie exactly.
    square = np.array([[0.75, 0.5], [0.5, 0.75], [0.25, 0.5], [0.5, 0.25]])[:ways]
    far = np.column_stack([np.linspace(0.0, 1.0, extra), np.full(extra, 0.995)])
    sensor = np.array([[0.5, 0.5]])
    for order in ([0, 1, 2, 3], [3, 2, 1, 0], [2, 0, 3, 1]):
        robots = np.concatenate([far, square[[i for i in order if i < ways]]])
        tied = extra + np.arange(ways)
        assert nearest_robot(sensor, robots)[0] == tied.min()
        assert nearest_robot_brute_force(sensor, robots)[0] == tied.min()


@pytest.mark.parametrize("spacing", [8, 4])  # 64 robots (KD-tree) and 16 robots (brute force)
def test_grid_of_coincident_distances_matches_brute_force(spacing):
    # Robots on a lattice offset so that every bisector between neighbours runs through a row
    # or column of the (8 x finer) sensor grid, and every lattice centre is a sensor equidistant
    # from four robots. All coordinates are dyadic, so these ties are exact in floating point.
    lattice = np.stack(np.meshgrid(np.arange(spacing), np.arange(spacing)), -1).reshape(-1, 2)
    robots = (lattice + 0.5) / spacing - 1 / (16 * spacing)
    sensors = grid_sensors(8 * spacing, 8 * spacing)
    brute = nearest_robot_brute_force(sensors, robots)
    d2 = ((sensors[:, None, :] - robots[None, :, :]) ** 2).sum(axis=2)
    tied = np.sum(d2 == d2.min(axis=1, keepdims=True), axis=1)
    assert np.sum(tied == 2) > 8 * spacing and np.sum(tied == 4) == (spacing - 1) ** 2
    np.testing.assert_array_equal(nearest_robot(sensors, robots), brute)
    tracker = PartitionTracker(sensors, 1.0 / len(sensors), static_readings=np.ones(len(sensors)))
    np.testing.assert_array_equal(tracker.update(robots).assignment, brute)
    np.testing.assert_array_equal(tracker.update(robots).assignment, brute)  # ties re-decided


@pytest.mark.parametrize("columns", (300, 2000))  # 300: just above _FEW_COLUMNS
@pytest.mark.parametrize("rows", (2, 12, 32, 255))
def test_first_minimum_is_argmin_with_ties_inf_and_nan(rows, columns):
    from masnet_mj.partition.nearest import _FEW_COLUMNS, _first_minimum

    assert _FEW_COLUMNS <= 300
    rng = np.random.default_rng(rows)
    d2 = rng.integers(0, 3, (rows, columns)).astype(float)  # many ties in every column
    d2[:, 5] = np.inf
    np.testing.assert_array_equal(_first_minimum(d2, d2.min(axis=0)), d2.argmin(axis=0))
    d2[rows - 1, 9] = np.nan  # argmin takes the first NaN
    np.testing.assert_array_equal(_first_minimum(d2, d2.min(axis=0)), d2.argmin(axis=0))
