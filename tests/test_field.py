import numpy as np

from masnet_mj.field import density, sensor_readings, threshold
from masnet_mj.placement import grid_cell_centres, grid_sensors, random_sensors, random_start

SOURCES = np.array([[0.3, 0.3], [0.7, 0.7]])
A = np.array([0.6, 0.6])
K = np.array([10.0, 10.0])


def test_density_matches_sum_of_gaussians():
    q = np.array([[0.3, 0.3], [0.5, 0.5], [0.0, 1.0]])
    expected = [
        0.6 + 0.6 * np.exp(-10 * 0.32),
        2 * 0.6 * np.exp(-10 * 0.08),
        0.6 * np.exp(-10 * (0.09 + 0.49)) + 0.6 * np.exp(-10 * (0.49 + 0.09)),
    ]
    np.testing.assert_allclose(density(q, SOURCES, A, K), expected)


def test_readings_below_threshold_read_zero():
    values = np.array([0.05, 0.0999, 0.1, 0.5])
    np.testing.assert_array_equal(threshold(values, 0.1), [0.0, 0.0, 0.1, 0.5])


def test_thresholded_readings_are_zero_or_at_least_s0():
    sensors = grid_sensors(50, 50)
    r = sensor_readings(sensors, SOURCES, A, K, 0.1)
    assert np.all((r == 0.0) | (r >= 0.1))
    assert 0 < np.count_nonzero(r) < len(r)


def test_noise_is_reproducible_and_never_negative():
    sensors = grid_sensors(20, 20)
    a = sensor_readings(sensors, SOURCES, A, K, 0.1, 0.05, np.random.default_rng(3))
    b = sensor_readings(sensors, SOURCES, A, K, 0.1, 0.05, np.random.default_rng(3))
    clean = sensor_readings(sensors, SOURCES, A, K, 0.1)
    np.testing.assert_array_equal(a, b)
    assert np.all(a >= 0.0)
    assert not np.array_equal(a, clean)


def test_grid_sensors_are_cell_centres():
    s = grid_sensors(4, 2)
    assert s.shape == (8, 2)
    np.testing.assert_allclose(sorted(set(s[:, 0])), [0.125, 0.375, 0.625, 0.875])
    np.testing.assert_allclose(sorted(set(s[:, 1])), [0.25, 0.75])


def test_grid_cell_centres_are_row_major_from_the_lower_left():
    centres = grid_cell_centres(4, 2, size=2.0).reshape(2, 4, 2)  # (row, column, xy)
    np.testing.assert_array_equal(centres[0, :, 0], [0.25, 0.75, 1.25, 1.75])
    np.testing.assert_array_equal(centres[:, 0, 1], [0.5, 1.5])  # row 0 along y ~ 0
    np.testing.assert_array_equal(centres[1, 3], [1.75, 1.5])
    np.testing.assert_array_equal(grid_sensors(4, 2, 2.0), centres.reshape(-1, 2))


def test_random_sensors_inside_arena_and_seeded():
    a = random_sensors(1000, np.random.default_rng(1))
    np.testing.assert_array_equal(a, random_sensors(1000, np.random.default_rng(1)))
    assert np.all((a >= 0) & (a <= 1))


def test_random_start_respects_box_and_separation():
    p = random_start(12, (0.02, 0.02), (0.2, 0.2), 0.05, np.random.default_rng(0))
    np.testing.assert_array_equal(
        p, random_start(12, (0.02, 0.02), (0.2, 0.2), 0.05, np.random.default_rng(0))
    )
    assert p.shape == (12, 2)
    assert np.all((p >= 0.02) & (p <= 0.2))
    d = np.linalg.norm(p[:, None] - p[None], axis=2) + np.eye(12)
    assert d.min() >= 0.05
