"""The mink layer's IK step: references are bounded, speed-limited and collision-free,
transparent when no limit binds, and a failed solve holds the robots and is counted."""

from __future__ import annotations

from typing import Any

import mink
import numpy as np
import pytest
import qpsolvers
from safety_cases import HULL_DIAMETER, SCENARIOS, mink_filter, mink_scenario

from masnet_mj import control, safety
from masnet_mj.scenario import ROBOT_RADIUS, load_scenario
from masnet_mj.simulation import Simulation

# --------------------------------------------------------------------------------------------
# One IK step.


@pytest.mark.parametrize("gain", [1.0, 0.3])
def test_reference_is_transparent_when_no_limit_binds(gain: float) -> None:
    # Robot 0 in open space with a near target; robot 1 far away (its pair is out of range).
    scenario = mink_scenario([[0.5, 0.5], [0.85, 0.85]])
    layer = mink_filter(scenario)
    p = np.array([[0.5, 0.5], [0.85, 0.85]])
    p_dot = np.array([[0.01, -0.02], [0.0, 0.0]])
    targets = np.array([[0.52, 0.49], [0.85, 0.85]])
    gains = np.array([gain, 1.0])
    ref = layer.filter(p, p_dot, targets, gains)
    assert not ref.failed
    kp, kd = scenario.control.kp * gains, scenario.control.kd
    through_mink = control.pd_acceleration(p, p_dot, ref.positions, ref.velocities, kp, kd)
    eq8 = control.pd_acceleration(p, p_dot, targets, 0.0, kp, kd)
    np.testing.assert_allclose(through_mink, eq8, rtol=1e-6, atol=1e-9)
    np.testing.assert_allclose(ref.positions, p + ref.velocities * layer.dt, atol=1e-12)


def test_reference_speed_is_capped_at_max_speed_per_axis() -> None:
    layer = mink_filter(mink_scenario([[0.5, 0.5], [0.1, 0.9]], max_speed=0.05))
    p = np.array([[0.5, 0.5], [0.1, 0.9]])
    ref = layer.filter(p, np.zeros_like(p), np.array([[0.9, 0.2], [0.1, 0.9]]), np.ones(2))
    speed = np.abs(ref.velocities[0])
    assert np.all(speed <= 0.05 + 1e-9)
    assert speed.max() == pytest.approx(0.05, rel=1e-6)  # the limit binds toward a far target
    assert ref.velocities[0, 0] > 0 and ref.velocities[0, 1] < 0


def test_reference_stays_inside_the_arena_near_a_wall() -> None:
    layer = mink_filter(mink_scenario([[0.97, 0.5], [0.5, 0.5]]))
    p = np.array([[0.97, 0.5], [0.5, 0.5]])
    upper = 1.0 - ROBOT_RADIUS  # the slide joint's range: the arena shrunk by the hull radius
    ref = layer.filter(p, np.zeros_like(p), np.array([[1.5, 0.5], [0.5, 0.5]]), np.ones(2))
    assert p[0, 0] < ref.positions[0, 0] <= upper
    assert ref.velocities[0, 0] == pytest.approx(layer.approach_rate * (upper - 0.97), rel=1e-6)


def test_closing_speed_of_a_pair_is_bounded_by_its_gap() -> None:
    min_distance = 0.005
    p = np.array([[0.40, 0.5], [0.46, 0.5]])
    layer = mink_filter(mink_scenario(p.tolist(), min_distance=min_distance))
    # Each robot heads for the other's centre (an encroach move), far faster than allowed.
    ref = layer.filter(p, np.zeros_like(p), p[::-1].copy(), np.ones(2))
    closing = ref.velocities[0, 0] - ref.velocities[1, 0]
    gap = 0.06 - HULL_DIAMETER
    assert closing == pytest.approx(layer.approach_rate * (gap - min_distance), rel=1e-4)
    assert np.allclose(ref.velocities[:, 1], 0.0, atol=1e-9)


def test_pair_inside_min_distance_is_made_to_part() -> None:
    # Within the minimum distance mink's own bound is 0 (no closing); ours keeps
    # approach_rate * (gap - min_distance), negative: even robots heading for each other part.
    p = np.array([[0.40, 0.5], [0.443, 0.5]])  # gap 0.003 < min_distance 0.005
    for solver in ("closed-form", "qp"):
        layer = mink_filter(mink_scenario(p.tolist(), min_distance=0.005))
        layer.solver = solver
        ref = layer.filter(p, np.zeros_like(p), p[::-1].copy(), np.ones(2))
        closing = ref.velocities[0, 0] - ref.velocities[1, 0]
        gap = 0.043 - HULL_DIAMETER
        assert closing == pytest.approx(layer.approach_rate * (gap - 0.005), rel=1e-4)
        assert closing < 0
        away = layer.filter(
            p, np.zeros_like(p), p + np.array([[-0.1, 0.0], [0.1, 0.0]]), np.ones(2)
        )
        assert away.velocities[0, 0] < 0 < away.velocities[1, 0]


# --------------------------------------------------------------------------------------------
# Failures.


@pytest.mark.parametrize(
    "error",
    [mink.NoSolutionFound("daqp"), qpsolvers.SolverError("daqp crashed"), ValueError("NaN in H")],
    ids=["no-solution", "solver-error", "value-error"],
)
def test_failed_solve_holds_position(monkeypatch: pytest.MonkeyPatch, error: Exception) -> None:
    def fail(*args: Any, **kwargs: Any) -> np.ndarray:
        raise error

    layer = mink_filter(mink_scenario([[0.3, 0.3], [0.6, 0.6]]))
    layer.solver = "qp"  # the closed form never fails; this is the QP's failure handling
    monkeypatch.setattr(mink, "solve_ik", fail)
    p = np.array([[0.3, 0.3], [0.6, 0.6]])
    ref = layer.filter(p, np.ones_like(p), np.array([[0.9, 0.9], [0.1, 0.1]]), np.ones(2))
    assert ref.failed
    np.testing.assert_array_equal(ref.positions, p)
    np.testing.assert_array_equal(ref.velocities, np.zeros_like(p))
    assert ref.solve_ms >= 0.0


def test_non_finite_solution_holds_position(monkeypatch: pytest.MonkeyPatch) -> None:
    layer = mink_filter(mink_scenario([[0.3, 0.3], [0.6, 0.6]]))
    layer.solver = "qp"
    nv = layer.configuration.model.nv
    monkeypatch.setattr(mink, "solve_ik", lambda *a, **k: np.full(nv, np.nan))
    p = np.array([[0.3, 0.3], [0.6, 0.6]])
    ref = layer.filter(p, np.zeros_like(p), np.array([[0.9, 0.9], [0.1, 0.1]]), np.ones(2))
    assert ref.failed
    np.testing.assert_array_equal(ref.positions, p)


def test_failed_solves_are_counted_and_robots_stay_put(monkeypatch: pytest.MonkeyPatch) -> None:
    def fail(*args: Any, **kwargs: Any) -> np.ndarray:
        raise mink.NoSolutionFound("daqp")

    monkeypatch.setattr(mink, "solve_ik", fail)
    scenario = load_scenario(SCENARIOS / "paper-static-cvt.toml", duration=0.2)
    sim = Simulation(scenario)
    assert isinstance(sim.safety, safety.MinkSafety)
    sim.safety.solver = "qp"
    result = sim.run()
    summary = result.summary()
    assert summary["safety_failures"] == scenario.n_ticks
    # Robots start at rest; a held reference at rest commands no force, so nobody moves.
    np.testing.assert_allclose(result.positions_final, sim.start, atol=1e-12)
