import numpy as np

from masnet_mj.control import pd_acceleration, pd_force, saturate

RNG = np.random.default_rng(7)


def test_pd_force_zero_at_target_at_rest():
    p = RNG.uniform(0, 1, (5, 2))
    f = pd_force(p, np.zeros((5, 2)), p, 0.0, kp=8.0, kd=5.0, mass=0.1, limit=0.2)
    np.testing.assert_array_equal(f, 0.0)


def test_pd_force_points_toward_target():
    p = RNG.uniform(0, 1, (50, 2))
    target = RNG.uniform(0, 1, (50, 2))
    f = pd_force(p, np.zeros((50, 2)), target, 0.0, kp=8.0, kd=5.0, mass=0.1, limit=0.2)
    e = target - p
    cos = np.sum(f * e, axis=1) / (np.linalg.norm(f, axis=1) * np.linalg.norm(e, axis=1))
    np.testing.assert_allclose(cos, 1.0, atol=1e-12)


def test_pd_force_saturates_at_limit_keeping_direction():
    p = np.zeros((1, 2))
    target = np.array([[3.0, 1.0]])
    f = pd_force(p, np.zeros((1, 2)), target, 0.0, kp=100.0, kd=0.0, mass=1.0, limit=0.2)
    assert np.max(np.abs(f)) == 0.2
    np.testing.assert_allclose(f[0, 1] / f[0, 0], 1.0 / 3.0)
    small = pd_force(p, np.zeros((1, 2)), 1e-4 * target, 0.0, kp=1.0, kd=0.0, mass=1.0, limit=0.2)
    np.testing.assert_allclose(small, 1e-4 * target)  # below the limit: untouched


def test_pd_derivative_damps_velocity_not_target_jumps():
    p = np.zeros((1, 2))
    v = np.array([[0.5, -0.2]])
    before = pd_acceleration(p, v, np.array([[0.1, 0.1]]), 0.0, kp=8.0, kd=5.0)
    after = pd_acceleration(p, v, np.array([[0.4, 0.1]]), 0.0, kp=8.0, kd=5.0)
    # A target jump of 0.3 changes u by exactly kp * 0.3: no derivative kick.
    np.testing.assert_allclose(after - before, [[8.0 * 0.3, 0.0]])
    np.testing.assert_allclose(before, [[8.0 * 0.1 - 5.0 * 0.5, 8.0 * 0.1 + 5.0 * 0.2]])


def test_pd_tracks_reference_velocity():
    p, v = np.zeros((1, 2)), np.array([[0.3, 0.0]])
    u = pd_acceleration(p, v, p, np.array([[0.3, 0.0]]), kp=8.0, kd=5.0)
    np.testing.assert_allclose(u, 0.0)


def test_per_robot_gain():
    p = np.zeros((2, 2))
    target = np.ones((2, 2))
    u = pd_acceleration(p, np.zeros((2, 2)), target, 0.0, kp=np.array([8.0, 2.4]), kd=5.0)
    np.testing.assert_allclose(u, [[8.0, 8.0], [2.4, 2.4]])


def test_saturate_handles_zero_force():
    np.testing.assert_array_equal(saturate(np.zeros((3, 2)), 0.2), 0.0)


def test_saturate_leaves_an_unsaturated_force_bit_for_bit():
    rng = np.random.default_rng(0)
    force = rng.uniform(-1.0, 1.0, (12, 2))
    force[0] = [-0.0, 1.0]  # the limit itself and a signed zero
    out = saturate(force, 1.0)
    assert out.tobytes() == force.tobytes()
    peak = np.abs(force).max(axis=1, keepdims=True)  # the general formula gives the same bits
    general = np.minimum(np.maximum(force * np.minimum(1.0, 1.0 / peak), -1.0), 1.0)
    assert out.tobytes() == general.tobytes()
