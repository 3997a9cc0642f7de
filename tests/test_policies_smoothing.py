import numpy as np

from masnet_mj.policies import Targets
from masnet_mj.policies.smoothing import TargetSmoother


def _targets(x, gain):
    return Targets(np.array([[x, 0.0]]), np.array([gain]), np.array([0]), np.array([0]))


def test_smoothed_force_is_the_mean_of_the_switching_forces():
    # Alternating targets 0 (gain 1) and 1 (gain 0.5): the mean force at p is
    # (1 (0 - p) + 0.5 (1 - p)) / 2, which the filtered gain times (target - p) must equal.
    smoother = TargetSmoother(tau=5.0, period=0.02)
    for tick in range(5000):
        out = smoother.smooth(_targets(0.0, 1.0) if tick % 2 else _targets(1.0, 0.5))
    p = -0.2
    filtered_force = out.gains[0] * (out.positions[0, 0] - p)
    mean_force = (1.0 * (0.0 - p) + 0.5 * (1.0 - p)) / 2  # 0.4
    assert abs(filtered_force - mean_force) < 1e-2 * abs(mean_force)


def test_zero_time_constant_passes_targets_through():
    t = _targets(0.4, 0.8)
    assert TargetSmoother(0.0, 0.02).smooth(t) is t


def test_reset_forgets_the_past():
    smoother = TargetSmoother(1.0, 0.02)
    smoother.smooth(_targets(0.0, 1.0))
    smoother.reset()
    np.testing.assert_array_equal(smoother.smooth(_targets(0.7, 1.0)).positions, [[0.7, 0.0]])
