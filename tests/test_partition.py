"""The fast assignment equals the brute-force rule exactly; cells' masses and centroids."""

import numpy as np
import pytest

from masnet_mj.metrics import information_uncertainty
from masnet_mj.partition import (
    PartitionTracker,
    nearest_robot,
    nearest_robot_brute_force,
    partition,
)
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


def _walk(rng, n, ticks):
    """Robot positions along a random walk with jumps and moments of exact ties."""
    robots = rng.uniform(0.05, 0.95, (n, 2))
    for tick in range(ticks):
        step = 0.05 if tick % 25 == 0 else 0.002
        robots = np.clip(robots + rng.normal(0.0, step, (n, 2)), 0.01, 0.99)
        if n >= 3 and tick % 10 == 5:
            # Robots 0, 1, 2 on dyadic points around (0.5, 0.5): sensors on the grid's middle
            # row and column are exactly tied.
            robots[:3] = [[0.375, 0.5], [0.625, 0.5], [0.5, 0.375]]
        yield robots.copy()


@pytest.mark.parametrize("n", [1, 3, 12, 33, 40])  # 33: pairs, one region; 40: 3 x 3
def test_tracker_equals_brute_force_at_every_tick(n):
    rng = np.random.default_rng(10 + n)
    sensors = grid_sensors(64, 64)
    readings = rng.uniform(0.0, 1.0, len(sensors)) * (rng.uniform(size=len(sensors)) > 0.3)
    static = PartitionTracker(sensors, 1.0 / len(sensors), static_readings=readings)
    per_tick = PartitionTracker(sensors, 1.0 / len(sensors))
    for robots in _walk(rng, n, 300):  # past the tracker's periodic refresh of its moments
        brute = nearest_robot_brute_force(sensors, robots)
        reference = partition(sensors, readings, robots, 1.0 / len(sensors), assignment=brute)
        for tracker, got in (
            (static, static.update(robots)),
            (per_tick, per_tick.update(robots, readings)),
        ):
            np.testing.assert_array_equal(got.assignment, brute)
            np.testing.assert_allclose(got.masses, reference.masses, rtol=1e-12, atol=1e-15)
            np.testing.assert_allclose(got.centroids, reference.centroids, rtol=0, atol=1e-12)
            h1 = information_uncertainty(sensors, readings, robots, brute, 1.0 / len(sensors))
            np.testing.assert_allclose(tracker.information_uncertainty(robots), h1, rtol=1e-11)


def test_tracker_redecides_only_sensors_near_a_boundary():
    rng = np.random.default_rng(3)
    sensors = grid_sensors(100, 100)
    tracker = PartitionTracker(sensors, 1e-4, static_readings=np.ones(len(sensors)))
    robots = rng.uniform(0.1, 0.9, (12, 2))
    tracker.update(robots)
    assert tracker.last_redecided == len(sensors)
    tracker.update(robots + 1e-4)  # a common shift of 0.1 mm
    # Only sensors within about 0.2 mm of a margin of zero can have changed cell: a thin
    # band along the cell boundaries, a few percent of the sensors at most.
    assert 0 < tracker.last_redecided < 0.05 * len(sensors)
    tracker.update(robots + 1e-4)  # no motion: only exact ties are looked at again
    assert tracker.last_redecided < 0.001 * len(sensors)


def test_tracker_partition_is_not_changed_by_later_updates():
    rng = np.random.default_rng(4)
    sensors = grid_sensors(50, 50)
    tracker = PartitionTracker(sensors, 4e-4, static_readings=np.ones(len(sensors)))
    robots = rng.uniform(0.1, 0.9, (6, 2))
    first = tracker.update(robots)
    kept = first.assignment.copy(), first.masses.copy(), first.centroids.copy()
    second = tracker.update(robots + np.array([0.05, -0.03]))
    assert not np.array_equal(second.assignment, kept[0])
    for before, now in zip(kept, first, strict=True):
        np.testing.assert_array_equal(now, before)
    with pytest.raises(ValueError):
        first.assignment[0] = 1  # read-only


def test_tracker_takes_readings_exactly_when_it_has_none():
    sensors = grid_sensors(10, 10)
    robots = np.array([[0.2, 0.2], [0.8, 0.8]])
    message = "update() takes readings exactly when the tracker was built without static_readings"
    with pytest.raises(ValueError, match=message.replace("(", r"\(").replace(")", r"\)")):
        PartitionTracker(sensors, 0.01, static_readings=np.ones(100)).update(robots, np.ones(100))
    with pytest.raises(ValueError, match="update"):
        PartitionTracker(sensors, 0.01).update(robots)


@pytest.mark.parametrize("use_tracker", [False, True])
def test_workloads_sum_to_total_sensed_mass(use_tracker):
    rng = np.random.default_rng(5)
    sensors = rng.uniform(0, 1, (5000, 2))
    readings = rng.uniform(0, 2, 5000)
    area = 1.0 / 5000
    tracker = PartitionTracker(sensors, area, static_readings=readings)
    for robots in _walk(rng, 9, 60):
        if use_tracker:
            part = tracker.update(robots)
        else:
            part = partition(sensors, readings, robots, area)
        np.testing.assert_allclose(part.masses.sum(), readings.sum() * area, rtol=1e-12)


@pytest.mark.parametrize("use_tracker", [False, True])
def test_centroid_lies_in_its_cells_bounding_box(use_tracker):
    rng = np.random.default_rng(6)
    sensors = grid_sensors(80, 80)
    centre = np.array([0.3, 0.6])
    readings = np.exp(-10 * np.sum((sensors - centre) ** 2, axis=1))
    tracker = PartitionTracker(sensors, 1 / 6400, static_readings=readings)
    for robots in _walk(rng, 12, 40):
        part = tracker.update(robots) if use_tracker else partition(sensors, readings, robots, 1)
        for i in range(len(robots)):
            members = sensors[part.assignment == i]
            lo, hi = members.min(axis=0), members.max(axis=0)
            assert np.all(part.centroids[i] >= lo) and np.all(part.centroids[i] <= hi)
            # and not merely the box: the readings' pull toward the plume shows
            assert not np.allclose(part.centroids[i], (lo + hi) / 2, atol=1e-9)


@pytest.mark.parametrize("use_tracker", [False, True])
def test_zero_mass_cell_keeps_robot_position(use_tracker):
    sensors = grid_sensors(40, 40)
    readings = np.where(sensors[:, 0] > 0.5, 1.0, 0.0)  # nothing to sense on the left half
    tracker = PartitionTracker(sensors, 1 / 1600, static_readings=readings)
    # Robot 0 on the silent half: a cell with sensors but no mass. Robot 3 on top of robot 2:
    # every tie goes to robot 2, so robot 3's cell has no sensor at all.
    robots = np.array([[0.123, 0.456], [0.75, 0.25], [0.75, 0.75], [0.75, 0.75]])
    for shift in ([0.0, 0.0], [0.01, 0.0], [0.02, -0.01]):
        moved = robots + np.array([[0, 0], shift, shift, shift])
        if use_tracker:
            part = tracker.update(moved)
        else:
            part = partition(sensors, readings, moved, 1)
        assert np.any(part.assignment == 0) and not np.any(part.assignment == 3)
        for empty in (0, 3):
            assert part.masses[empty] == 0.0
            np.testing.assert_array_equal(part.centroids[empty], moved[empty])
        assert np.all(part.masses[1:3] > 0.0)


def test_cell_losing_all_its_mass_has_exactly_zero_mass():
    rng = np.random.default_rng(7)
    sensors = grid_sensors(40, 40)
    # Irregular readings on the right half: adding and removing them in a different order
    # leaves rounding behind, which must not pass for mass.
    readings = np.where(sensors[:, 0] > 0.5, rng.uniform(0.1, 1.0, len(sensors)), 0.0)
    tracker = PartitionTracker(sensors, 1 / 1600, static_readings=readings)
    others = np.array([[0.75, 0.25], [0.75, 0.75]])
    for x in np.linspace(0.8, 0.1, 15):  # robot 0 walks from the plume onto the silent half
        part = tracker.update(np.concatenate([[[x, 0.3]], others]))
    assert part.masses[0] == 0.0
    np.testing.assert_array_equal(part.centroids[0], [0.1, 0.3])


def test_tracker_sums_moments_afresh_periodically():
    rng = np.random.default_rng(8)
    sensors = grid_sensors(30, 30)
    readings = rng.uniform(0.0, 1.0, len(sensors))
    tracker = PartitionTracker(sensors, 1 / 900, static_readings=readings)
    fresh = PartitionTracker(sensors, 1 / 900)
    robots = rng.uniform(0.1, 0.9, (5, 2))
    matches = 0
    for _ in range(600):
        robots = np.clip(robots + rng.normal(0.0, 0.01, robots.shape), 0.01, 0.99)
        tracker.update(robots)
        fresh.update(robots, readings)
        # Incremental updates differ from a fresh sum in the last bits; a refresh removes that.
        matches += np.array_equal(tracker.moments, fresh.moments)
    assert 2 <= matches < 100


def test_tracker_follows_robots_across_regions():
    # 36 robots: the tracker keeps its budgets per region (3 x 3 here). Robot 0 alone in the
    # lower left, 34 in the upper right; robot 35 walks in from the right, where its steps do
    # not count for the lower left at first, then leaps back: the sensors it leaves behind and
    # those it arrives among must be re-decided all the same.
    rng = np.random.default_rng(9)
    sensors = grid_sensors(90, 90)
    cluster = rng.uniform(0.7, 0.95, (34, 2))
    path = [np.array([x, 0.15]) for x in np.arange(0.95, 0.04, -0.01)]
    path += [np.array([0.9, 0.9]), np.array([0.1, 0.12]), np.array([0.5, 0.5])]
    tracker = PartitionTracker(sensors, 1 / 8100, static_readings=np.ones(len(sensors)))
    for mover in path:
        robots = np.vstack([[0.15, 0.15], cluster, mover])
        np.testing.assert_array_equal(
            tracker.update(robots).assignment, nearest_robot_brute_force(sensors, robots)
        )
