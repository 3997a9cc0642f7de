"""A robot removed from the scene by a fault is no obstacle to the others' references."""

import numpy as np
import pytest
from test_safety_groups import layers

# Robot 0 heads right through robot 1, whose hull is 6 mm away (min_distance is 5 mm).
POSITIONS = np.array([[0.3, 0.5], [0.346, 0.5], [0.3, 0.2]])
TARGETS = np.array([[0.7, 0.5], [0.346, 0.5], [0.3, 0.2]])


def _closing_speed(layer) -> float:
    """How fast robot 0 closes on robot 1 [m/s] (robot 1 may be pushed ahead of it)."""
    reference = layer.filter(POSITIONS, np.zeros_like(POSITIONS), TARGETS, np.ones(3))
    assert not reference.failed
    return float(reference.velocities[0, 0] - reference.velocities[1, 0])


@pytest.mark.parametrize("grouped", [True, False])
def test_removed_robot_rows_are_dropped_and_reset_restores_them(grouped: bool) -> None:
    layer = layers(POSITIONS)[0 if grouped else 1]
    blocked = _closing_speed(layer)
    # Only part of the 1 mm left before min_distance may close in a tick (0.05 m/s = 1 mm).
    assert blocked < 0.05
    layer.remove(1)
    # Robot 1's row is gone: robot 0 drives at max_speed, robot 1 stays on its target.
    assert _closing_speed(layer) == pytest.approx(0.1, abs=1e-6)
    layer.reset()
    assert _closing_speed(layer) == pytest.approx(blocked, abs=1e-9)


def test_removing_one_robot_keeps_the_rows_of_the_others() -> None:
    whole = layers(POSITIONS)[1]
    whole.remove(2)  # far from the pair: robot 0 is still held back by robot 1
    assert _closing_speed(whole) < 0.05
