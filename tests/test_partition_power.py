import numpy as np

from masnet_mj.partition import nearest_robot_brute_force
from masnet_mj.partition.power import (
    BRUTE_FORCE_MAX_ROBOTS,
    power_assignment,
    power_assignment_brute_force,
    power_costs,
)


def test_zero_weights_give_the_voronoi_assignment():
    rng = np.random.default_rng(0)
    sensors, robots = rng.uniform(0, 1, (2000, 2)), rng.uniform(0, 1, (12, 2))
    assignment, _ = power_assignment(sensors, robots, np.zeros(12))
    np.testing.assert_array_equal(assignment, nearest_robot_brute_force(sensors, robots))


def test_lifted_kdtree_equals_brute_force_for_many_robots():
    rng = np.random.default_rng(1)
    n = BRUTE_FORCE_MAX_ROBOTS + 40
    sensors, robots = rng.uniform(0, 1, (5000, 2)), rng.uniform(0, 1, (n, 2))
    weights = rng.uniform(-0.01, 0.01, n)
    fast, fast_cost = power_assignment(sensors, robots, weights)
    slow, slow_cost = power_assignment_brute_force(sensors, robots, weights)
    np.testing.assert_array_equal(fast, slow)
    np.testing.assert_allclose(fast_cost, slow_cost, atol=1e-12)


def test_assigned_cost_is_the_minimum_power_cost():
    rng = np.random.default_rng(2)
    sensors, robots = rng.uniform(0, 1, (500, 2)), rng.uniform(0, 1, (5, 2))
    weights = rng.uniform(-0.05, 0.05, 5)
    _, cost = power_assignment(sensors, robots, weights)
    np.testing.assert_array_equal(cost, power_costs(sensors, robots, weights).min(axis=1))


def test_raising_a_weight_grows_its_cell():
    rng = np.random.default_rng(3)
    sensors, robots = rng.uniform(0, 1, (3000, 2)), rng.uniform(0, 1, (6, 2))
    before, _ = power_assignment(sensors, robots, np.zeros(6))
    weights = np.zeros(6)
    weights[2] = 0.02
    after, _ = power_assignment(sensors, robots, weights)
    assert np.count_nonzero(after == 2) > np.count_nonzero(before == 2)
    assert np.all(after[before == 2] == 2)  # robot 2 keeps every sensor it had
