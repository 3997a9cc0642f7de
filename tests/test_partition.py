"""The partition, stateless and tracked: equal to the brute force, masses and centroids."""

import numpy as np
import pytest

from masnet_mj.metrics import information_uncertainty
from masnet_mj.partition import (
    PartitionTracker,
    centroids_from_moments,
    nearest_robot_brute_force,
    partition,
)
from masnet_mj.placement import grid_sensors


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


def test_centroid_is_first_moment_over_mass_and_massless_cell_keeps_its_robot():
    robots = np.array([[0.1, 0.2], [0.3, 0.4], [0.5, 0.6]])
    masses = np.array([2.0, 0.0, 4.0])
    moments = np.array([[1.0, 0.5], [7.0, 7.0], [-2.0, 1.0]])  # cell 1's moments are ignored
    np.testing.assert_array_equal(
        centroids_from_moments(masses, moments, robots), [[0.5, 0.25], robots[1], [-0.5, 0.25]]
    )
    # Moments taken from an origin: the origin is added back, but not to a massless cell's robot.
    np.testing.assert_array_equal(
        centroids_from_moments(masses, moments, robots, np.array([0.5, 0.5])),
        [[1.0, 0.75], robots[1], [0.0, 0.75]],
    )
    got = centroids_from_moments(masses, moments, robots)
    got[1] = 9.0
    assert robots[1, 0] == 0.3  # a new array, not the robots'


def test_tracker_due_sensors_are_those_of_a_full_scan():
    # One region: the due sensors come from a scan's candidates; they must be every sensor whose
    # key has run out, at every update, while the robots move and the spending varies.
    rng = np.random.default_rng(3)
    sensors = grid_sensors(60, 60)
    robots = rng.uniform(0.1, 0.9, (12, 2))
    tracker = PartitionTracker(sensors, 1.0 / len(sensors))
    spend = tracker._spend
    checked = []

    def checked_spend(now: np.ndarray, previous: np.ndarray) -> np.ndarray:
        due = spend(now, previous)
        full_scan = (tracker._key <= tracker._budget[0] + tracker._tol).nonzero()[0]
        np.testing.assert_array_equal(due, full_scan)
        checked.append(len(due))
        return due

    tracker._spend = checked_spend  # type: ignore[method-assign]
    for tick in range(120):
        tracker.update(robots, np.ones(len(sensors)))
        robots = np.clip(robots + rng.normal(0, 0.004 * (1 + tick % 7), robots.shape), 0, 1)
    assert len(checked) == 119 and 0 < min(checked) and max(checked) < len(sensors)


def test_regions_spread_is_the_largest_step_over_each_3x3_block():
    from scipy.ndimage import maximum_filter

    from masnet_mj.partition.regions import Regions

    rng = np.random.default_rng(5)
    regions = Regions(rng.uniform(0, 3, (5000, 2)), 100)
    assert regions.side == 5
    for _ in range(20):
        robots = rng.uniform(0, 3, (100, 2))
        moves = rng.uniform(0, 0.01, 100)
        before, after = regions.of(robots), regions.of(robots + rng.normal(0, 0.5, robots.shape))
        largest = np.zeros(regions.count)
        np.maximum.at(largest, before, moves)
        np.maximum.at(largest, after, moves)
        block = maximum_filter(largest.reshape(5, 5), size=3, mode="constant").ravel()
        np.testing.assert_array_equal(regions.spread(moves, before, after), block)
