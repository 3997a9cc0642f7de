"""Sensors to robots: losses at the rate asked, sums of exactly the readings that got through,
range, delay, and what a robot without readings does."""

from __future__ import annotations

import numpy as np
import pytest

from masnet_mj.network.readings import ReadingChannel
from masnet_mj.partition import partition

CELL_AREA = 1e-4


def _scene(m: int = 4000, n: int = 5, seed: int = 0):
    rng = np.random.default_rng(seed)
    sensors = rng.uniform(0.0, 1.0, (m, 2))
    robots = rng.uniform(0.1, 0.9, (n, 2))
    # Gas on part of the arena only, so that some readings are 0.
    readings = np.where(sensors[:, 0] < 0.7, rng.uniform(0.0, 1.0, m), 0.0)
    return sensors, robots, readings, partition(sensors, readings, robots, CELL_AREA)


def _channel(sensors, n, *, loss=0.0, sensor_range=None, delay=0, seed=7):
    return ReadingChannel(
        sensors,
        CELL_AREA,
        n,
        loss=loss,
        sensor_range=sensor_range,
        delay_ticks=delay,
        rng=np.random.default_rng(seed),
    )


@pytest.mark.parametrize("loss", [0.05, 0.3, 0.8])
def test_each_reading_is_lost_with_the_loss_probability(loss):
    channel = _channel(np.zeros((20000, 2)), 1, loss=loss)
    lost = np.zeros(20000)
    periods = 50
    for _ in range(periods):
        index = channel.lost_sensors(20000)
        assert np.all(np.diff(index) > 0) and (len(index) == 0 or index[-1] < 20000)
        lost[index] += 1
    # Overall within 4 standard errors; per sensor, the count over the periods is binomial.
    total = lost.sum() / (20000 * periods)
    assert abs(total - loss) < 4 * np.sqrt(loss * (1 - loss) / (20000 * periods))
    assert abs(lost.var() - periods * loss * (1 - loss)) < 0.1 * periods * loss * (1 - loss)


@pytest.mark.parametrize("loss", [0.2, 0.7])  # subtracted from the truth, and summed directly
def test_belief_is_the_centroid_and_mass_of_the_readings_that_got_through(loss):
    sensors, robots, readings, part = _scene()
    channel = _channel(sensors, len(robots), loss=loss)
    twin = _channel(sensors, len(robots), loss=loss)  # the same stream: the same losses
    channel.send(0, robots, part, readings)
    beliefs = channel.receive(0, robots)
    kept = np.ones(len(sensors), dtype=bool)
    kept[twin.lost_sensors(len(sensors))] = False
    expected = partition(sensors[kept], readings[kept], robots, 1.0, part.assignment[kept])
    np.testing.assert_allclose(beliefs.masses, expected.masses, rtol=1e-12)
    np.testing.assert_allclose(beliefs.centroids, expected.centroids, rtol=1e-12, atol=1e-14)
    assert channel.sent == len(sensors) and channel.lost == np.count_nonzero(~kept)
    # The truth differs by more than rounding: the loss changed what each robot believes.
    assert np.max(np.abs(beliefs.masses - part.masses / CELL_AREA)) > 1.0


def test_no_loss_believes_the_truth():
    sensors, robots, readings, part = _scene()
    channel = _channel(sensors, len(robots))
    channel.send(0, robots, part, readings)
    beliefs = channel.receive(0, robots)
    np.testing.assert_allclose(beliefs.masses * CELL_AREA, part.masses, rtol=1e-12)
    np.testing.assert_allclose(beliefs.centroids, part.centroids, rtol=1e-12)


def test_sensors_out_of_range_report_to_nobody():
    sensors = np.array([[0.1, 0.1], [0.12, 0.1], [0.9, 0.9], [0.5, 0.9]])
    robots = np.array([[0.1, 0.12], [0.9, 0.5]])
    readings = np.array([1.0, 3.0, 2.0, 5.0])
    part = partition(sensors, readings, robots, CELL_AREA)
    # Robot 0 is within 0.05 m of sensors 0 and 1; robot 1 is 0.4 m from sensors 2 and 3.
    channel = _channel(sensors, 2, sensor_range=0.05)
    channel.send(0, robots, part, readings)
    beliefs = channel.receive(0, robots)
    assert (channel.sent, channel.unreported, channel.lost) == (2, 2, 0)
    np.testing.assert_allclose(beliefs.masses, [4.0, 0.0])
    np.testing.assert_allclose(beliefs.centroids[0], [(0.1 + 3 * 0.12) / 4, 0.1])
    # Nothing reached robot 1: it holds still at its own position, and knows of no workload.
    np.testing.assert_array_equal(beliefs.centroids[1], robots[1])
    assert beliefs.stamps.tolist() == [0, -1]


def test_readings_arrive_the_delay_later():
    sensors, robots, readings, _ = _scene(m=500, n=3)
    channel = _channel(sensors, 3, delay=2)
    sent = []
    for tick in range(5):
        moved = robots + 0.01 * tick
        part = partition(sensors, readings, moved, CELL_AREA)
        sent.append(part)
        channel.send(tick, moved, part, readings)
        beliefs = channel.receive(tick, moved)
        if tick < 2:  # nothing arrived yet: every robot holds still, with no workload
            np.testing.assert_array_equal(beliefs.centroids, moved)
            assert not beliefs.masses.any() and (beliefs.stamps == -1).all()
        else:  # the cells of two ticks ago
            np.testing.assert_allclose(beliefs.centroids, sent[tick - 2].centroids, rtol=1e-12)
            assert (beliefs.stamps == tick - 2).all()


def test_a_robot_that_receives_nothing_keeps_its_last_belief():
    sensors, robots, readings, part = _scene(m=500, n=3)
    channel = _channel(sensors, 3)
    channel.send(0, robots, part, readings)
    before = channel.receive(0, robots)
    channel.loss = 1.0  # from now on every reading is lost
    moved = robots + 0.05
    channel.send(1, moved, partition(sensors, readings, moved, CELL_AREA), readings)
    after = channel.receive(1, moved)
    np.testing.assert_array_equal(after.centroids, before.centroids)
    np.testing.assert_array_equal(after.masses, before.masses)
    assert (after.stamps == 0).all()  # the information acted on is a tick old


def test_a_cell_of_zero_readings_has_its_robot_as_centroid():
    sensors = np.array([[0.1, 0.1], [0.9, 0.9]])
    robots = np.array([[0.2, 0.2], [0.8, 0.8]])
    readings = np.array([1.0, 0.0])
    part = partition(sensors, readings, robots, CELL_AREA)
    channel = _channel(sensors, 2)
    channel.send(0, robots, part, readings)
    beliefs = channel.receive(0, robots)
    np.testing.assert_array_equal(beliefs.centroids[1], robots[1])
    assert beliefs.masses[1] == 0.0 and beliefs.stamps[1] == 0  # received: a zero reading


def test_losing_all_of_a_cells_gas_leaves_exactly_no_mass():
    # Robot 1's only positive reading is lost and a zero one gets through: by subtraction its
    # mass would be a few ulps; it must be exactly 0, so that its centroid is its position.
    # This reading and cell area make (phi Delta A) / Delta A one ulp above phi.
    area, phi = 1e-3 / 3, 0.9807371998012386
    assert (phi * area) / area > phi
    sensors = np.array([[0.1, 0.1], [0.12, 0.1], [0.9, 0.9], [0.88, 0.9], [0.2, 0.1]])
    robots = np.array([[0.1, 0.12], [0.9, 0.88]])
    readings = np.array([0.3, 0.7, phi, 0.0, 0.4])
    part = partition(sensors, readings, robots, area)
    channel = ReadingChannel(
        sensors, area, 2, loss=0.0, sensor_range=None, delay_ticks=0, rng=np.random.default_rng()
    )
    channel.lost_sensors = lambda m: np.array([2])  # type: ignore[method-assign]
    channel.send(0, robots, part, readings)
    beliefs = channel.receive(0, robots)
    assert beliefs.masses[1] == 0.0
    np.testing.assert_array_equal(beliefs.centroids[1], robots[1])
