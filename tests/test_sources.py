import numpy as np

from masnet_mj.sources import make_source_motion

START = np.array([[0.3, 0.3], [0.3, 0.7], [0.7, 0.3], [0.7, 0.7]])


def _motion(kind, speed=0.05, seed=0):
    return make_source_motion(
        kind,
        START,
        speed=speed,
        drift_time=1.0,
        evade_radius=0.25,
        margin=0.1,
        rng=np.random.default_rng(seed),
    )


def test_static_sources_do_not_move():
    m = _motion("static")
    for _ in range(100):
        m.step(0.02, np.array([[0.31, 0.31]]))
    np.testing.assert_array_equal(m.positions, START)


def test_drift_stays_inside_and_under_speed():
    m = _motion("drift", speed=0.2)
    prev = m.positions.copy()
    moved = 0.0
    for _ in range(3000):
        m.step(0.02, np.zeros((1, 2)))
        assert np.all((m.positions >= 0.1) & (m.positions <= 0.9))
        step = np.linalg.norm(m.positions - prev, axis=1)
        assert np.all(step <= 0.2 * 0.02 + 1e-12)
        moved += step.sum()
        prev = m.positions.copy()
    assert moved > 1.0  # it does move


def test_drift_is_reproducible():
    a, b = _motion("drift", seed=4), _motion("drift", seed=4)
    for _ in range(50):
        a.step(0.02, np.zeros((1, 2)))
        b.step(0.02, np.zeros((1, 2)))
    np.testing.assert_array_equal(a.positions, b.positions)


def test_evasive_source_flees_near_robot_only():
    m = _motion("evasive", speed=0.05)
    robot = np.array([[0.25, 0.3]])  # 0.05 west of source 0, far from the others
    m.step(0.02, robot)
    np.testing.assert_allclose(m.positions[0], [0.3 + 0.05 * 0.02, 0.3])
    np.testing.assert_array_equal(m.positions[1:], START[1:])
