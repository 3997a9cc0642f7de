import numpy as np

from masnet_mj.metrics import (
    information_uncertainty,
    mean_centroid_distance,
    min_pair_distance,
    workload_imbalance,
)
from masnet_mj.partition import partition
from masnet_mj.placement import grid_sensors


def test_h1_equals_double_sum_of_eq2():
    rng = np.random.default_rng(0)
    sensors = rng.uniform(0, 1, (200, 2))
    readings = rng.uniform(0, 1, 200)
    robots = rng.uniform(0, 1, (4, 2))
    assign = rng.integers(0, 4, 200)
    expected = sum(np.sum((sensors[j] - robots[assign[j]]) ** 2) * readings[j] for j in range(200))
    got = information_uncertainty(sensors, readings, robots, assign, 0.5)
    np.testing.assert_allclose(got, 0.5 * expected)


def test_h1_approximates_the_integral_independent_of_resolution():
    # One robot at the centre, uniform density 1: integral of |q - c|^2 over the square = 1/6.
    for n in (50, 200):
        sensors = grid_sensors(n, n)
        readings = np.ones(len(sensors))
        robot = np.array([[0.5, 0.5]])
        part = partition(sensors, readings, robot, 1.0 / len(sensors))
        h1 = information_uncertainty(sensors, readings, robot, part.assignment, 1 / len(sensors))
        np.testing.assert_allclose(h1, 1 / 6, rtol=1e-3)
        np.testing.assert_allclose(part.masses, [1.0])


def test_h2_zero_iff_balanced():
    assert workload_imbalance(np.full(6, 0.3)) == 0.0
    np.testing.assert_allclose(workload_imbalance(np.array([0.0, 0.2])), 0.02)


def test_mean_centroid_distance():
    p = np.zeros((2, 2))
    c = np.array([[0.3, 0.4], [0.0, 0.0]])
    assert mean_centroid_distance(p, c) == 0.25


def test_min_pair_distance():
    p = np.array([[0.1, 0.1], [0.5, 0.5], [0.1, 0.13]])
    np.testing.assert_allclose(min_pair_distance(p), 0.03)
    assert min_pair_distance(p[:1]) == float("inf")
