"""The references that need no solver: the target itself, and holding still."""

from __future__ import annotations

import numpy as np
import pytest

from masnet_mj.safety import PassThrough, ReferenceFilter, hold


def test_pass_through_tracks_the_target_at_rest() -> None:
    targets = np.array([[0.3, 0.4], [0.9, 0.1]])
    ref = PassThrough().filter(np.zeros((2, 2)), np.ones((2, 2)), targets, np.array([1.0, 0.3]))
    np.testing.assert_array_equal(ref.positions, targets)
    np.testing.assert_array_equal(ref.velocities, np.zeros((2, 2)))
    assert not ref.failed
    assert ref.solve_ms == 0.0


def test_hold_keeps_the_robots_where_they_are_at_rest_and_fails() -> None:
    positions = np.array([[0.3, 0.4], [0.9, 0.1]])
    ref = hold(positions, 1.5)
    positions[0, 0] = 0.5  # the reference is a copy, not a view of the caller's array
    np.testing.assert_array_equal(ref.positions, [[0.3, 0.4], [0.9, 0.1]])
    np.testing.assert_array_equal(ref.velocities, np.zeros((2, 2)))
    assert ref.failed
    assert ref.solve_ms == 1.5


def test_a_filter_must_implement_filter() -> None:
    class Incomplete(ReferenceFilter):
        pass

    with pytest.raises(TypeError, match="abstract method"):
        Incomplete()  # type: ignore[abstract]
