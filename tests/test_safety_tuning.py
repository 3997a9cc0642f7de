"""The layer's gains, derived from the PD law: a gap closed at the approach rate never
overshoots, a pair entering range at the worst closing speed stops short, and the task gain
turns the tracked reference into eq. 8."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from masnet_mj import control
from masnet_mj.exceptions import MasnetError
from masnet_mj.safety import Tuning, derive_tuning

# (kp [1/s^2], kd [1/s], dt [s]): the shipped control gains, then stiffer and softer ones.
GAINS = [(8.0, 5.0, 0.02), (50.0, 2.0, 0.01), (1.0, 20.0, 0.1)]


def tuning(kp: float, kd: float, dt: float) -> Tuning:
    return derive_tuning(kp=kp, kd=kd, dt=dt, max_speed=0.1, min_distance=0.005)


def gap_left(t: Tuning, s0: float, closing: float, duration: float) -> np.ndarray:
    """s(t) of s'' + kd s' + (kd + kp dt) lam s = 0 from s(0) = s0, s'(0) = -closing."""
    stiffness = (t.kd + t.kp * t.dt) * t.approach_rate

    def rhs(_: float, y: np.ndarray) -> list[float]:
        return [y[1], -t.kd * y[1] - stiffness * y[0]]

    solution = solve_ivp(
        rhs, (0.0, duration), [s0, -closing], rtol=1e-11, atol=1e-15, dense_output=True
    )
    return solution.sol(np.linspace(0.0, duration, 20001))[0]


@pytest.mark.parametrize(("kp", "kd", "dt"), GAINS)
def test_a_gap_closed_at_the_approach_rate_never_overshoots(
    kp: float, kd: float, dt: float
) -> None:
    t = tuning(kp, kd, dt)
    s = gap_left(t, 0.01, 0.0, 10.0 / t.approach_rate)
    # Overdamped from rest: s decays monotonically (to within the integration's 1e-15).
    assert s.min() > -1e-12
    assert np.all(np.diff(s) <= 1e-15)


@pytest.mark.parametrize(("kp", "kd", "dt"), GAINS)
def test_a_pair_entering_range_at_the_worst_speed_stops_short(
    kp: float, kd: float, dt: float
) -> None:
    t = tuning(kp, kd, dt)
    s0 = t.detection_distance - t.min_distance
    worst = 2.0 * math.sqrt(2.0) * t.max_speed
    duration = 10.0 / t.approach_rate
    assert gap_left(t, s0, worst, duration).min() > -1e-9 * s0
    # And the bound is tight: a little faster, or a little nearer, and the gap is crossed.
    assert gap_left(t, s0, 1.05 * worst, duration).min() < -1e-3 * s0
    assert gap_left(t, 0.95 * s0, worst, duration).min() < -1e-3 * s0


@pytest.mark.parametrize(("kp", "kd", "dt"), GAINS)
def test_task_gain_turns_the_tracked_reference_into_eq8(kp: float, kd: float, dt: float) -> None:
    t = tuning(kp, kd, dt)
    p = np.array([[0.2, 0.3], [0.7, 0.6]])
    p_dot = np.array([[0.05, -0.01], [0.0, 0.02]])
    targets = np.array([[0.25, 0.1], [0.7, 0.9]])
    gains = np.array([1.0, 0.3])
    velocity = t.approach_fraction(gains)[:, None] * (targets - p) / dt
    tracked = control.pd_acceleration(p, p_dot, p + velocity * dt, velocity, kp * gains, kd)
    eq8 = control.pd_acceleration(p, p_dot, targets, 0.0, kp * gains, kd)
    np.testing.assert_allclose(tracked, eq8, rtol=1e-12, atol=1e-12)


def test_mink_gains_stay_within_mink_range() -> None:
    # A long period would ask for a limit gain above 1, which mink does not accept.
    t = tuning(0.0, 50.0, 1.0)
    assert t.approach_rate * t.dt > 1.0
    assert t.configuration_gain == t.collision_gain == 1.0


def test_non_positive_kd_is_refused() -> None:
    with pytest.raises(MasnetError) as info:
        tuning(8.0, 0.0, 0.02)
    assert str(info.value) == "safety.mode = 'mink' needs control.kd > 0"
