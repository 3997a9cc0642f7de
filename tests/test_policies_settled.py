"""The settling keys that end a consensus still: ``encroach = "expected"`` and ``hold_distance``."""

from pathlib import Path

import numpy as np

from masnet_mj.graph import adjacency
from masnet_mj.policies import MODE_CVT, MODE_ENCROACH
from masnet_mj.policies.consensus import consensus_targets
from masnet_mj.policies.hold import TargetHold
from masnet_mj.policies.targets import Targets
from masnet_mj.scenario import load_scenario
from masnet_mj.simulation import Simulation
from masnet_mj.tick import TickState

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"


def _net():
    robots = np.array([[0.2, 0.5], [0.6, 0.5], [0.6, 0.8], [0.9, 0.1]])
    centroids = robots + np.array([[0.03, -0.01], [0.0, 0.02], [-0.02, 0.0], [0.01, 0.01]])
    masses = np.array([0.1, 0.13, 0.4, 0.4])  # robots 2 and 3 tie: no gap, rho_0 = 0
    links = np.array([[0, 1], [1, 2], [2, 3]])
    return robots, centroids, masses, adjacency(4, links)


def _force(t: Targets, robots: np.ndarray) -> np.ndarray:
    """The PD law's spring term per unit kp: gain * (target - p)."""
    return t.gains[:, None] * (t.positions - robots)


def test_expected_rule_drives_with_the_random_rules_mean_force():
    robots, centroids, masses, adj = _net()
    expected = consensus_targets(
        robots, centroids, masses, adj, np.random.default_rng(0), 0.6, rule="expected"
    )
    rng = np.random.default_rng(1)
    draws = 40_000
    mean = sum(
        _force(consensus_targets(robots, centroids, masses, adj, rng, 0.6), robots)
        for _ in range(draws)
    )
    mean = mean / draws
    # Robot 0: rho_0 = 0.3 toward robot 1 is the only random one (1 and 2 have rho_0 >= 1 or
    # lead); the sampling error of its mean force is about 0.25 * sqrt(0.21 / 40000) ~ 6e-4.
    np.testing.assert_allclose(_force(expected, robots), mean, atol=3e-3)
    # ... and exactly: (1 - rho_0)(c - p) + rho_0 g (p_m - p) for robot 0.
    exact = 0.7 * (centroids[0] - robots[0]) + 0.3 * 0.6 * (robots[1] - robots[0])
    np.testing.assert_allclose(_force(expected, robots)[0], exact, rtol=1e-12)


def test_expected_rule_leaves_leaders_and_balanced_robots_on_cvt():
    robots, centroids, masses, adj = _net()
    t = consensus_targets(
        robots, centroids, masses, adj, np.random.default_rng(0), 0.6, 0.0, "expected"
    )
    # Robot 2 is the busiest of its neighbours; robot 3 ties with it (no gap, rho_0 = 0).
    for i in (2, 3):
        assert t.modes[i] == MODE_CVT and t.leaders[i] == i and t.gains[i] == 1.0
        np.testing.assert_array_equal(t.positions[i], centroids[i])
    assert t.modes[0] == MODE_ENCROACH and t.leaders[0] == 1
    # Robot 1 has rho_0 = clip(0.27 / 0.13) = 1: all its weight is on its leader, at gain g.
    np.testing.assert_allclose(t.positions[1], robots[2])
    assert t.gains[1] == 0.6


def test_expected_rule_draws_the_same_random_stream():
    robots, centroids, masses, adj = _net()
    a, b = np.random.default_rng(5), np.random.default_rng(5)
    consensus_targets(robots, centroids, masses, adj, a, 0.6, rule="expected")
    consensus_targets(robots, centroids, masses, adj, b, 0.6)
    assert a.uniform() == b.uniform()


def _targets(points):
    points = np.asarray(points, dtype=float)
    n = len(points)
    return Targets(points, np.ones(n), np.zeros(n, int), np.arange(n))


def test_hold_keeps_close_robots_still_with_hysteresis():
    hold = TargetHold(0.01)
    robots = np.zeros((3, 2))
    t = hold.hold(_targets([[0.005, 0], [0.015, 0], [0.03, 0]]), robots)
    np.testing.assert_array_equal(t.positions, [[0, 0], [0.015, 0], [0.03, 0]])
    # Robot 0's target drifts to 1.5 d: still held (release at 2 d); robot 1 at 1.5 d never was.
    t = hold.hold(_targets([[0.015, 0], [0.015, 0], [0.03, 0]]), robots)
    np.testing.assert_array_equal(t.positions, [[0, 0], [0.015, 0], [0.03, 0]])
    t = hold.hold(_targets([[0.021, 0], [0.015, 0], [0.03, 0]]), robots)
    np.testing.assert_array_equal(t.positions, [[0.021, 0], [0.015, 0], [0.03, 0]])
    hold.reset()
    assert hold.holding is None


def test_zero_hold_distance_passes_targets_through():
    t = _targets([[0.0, 0.0], [0.5, 0.5]])
    assert TargetHold(0.0).hold(t, np.zeros((2, 2))) is t


class _Speeds:
    def __init__(self) -> None:
        self.speeds: list[np.ndarray] = []

    def __call__(self, state: TickState) -> None:
        self.speeds.append(np.hypot(state.velocities[:, 0], state.velocities[:, 1]))


def _tail(overrides: list[str]) -> tuple[float, float]:
    """(H2 tail mean, largest robot speed over the last 2 s [m/s]) of a 30 s run, seed 0."""
    scenario = load_scenario(SCENARIOS / "paper-static-consensus.toml", overrides, duration=30.0)
    speeds = _Speeds()
    summary = Simulation(scenario).run([speeds]).summary()
    return summary["h2_tail_mean"], float(np.max(speeds.speeds[-100:]))


def test_expected_rule_with_hold_ends_still_and_as_balanced_as_the_paper_rule():
    paper_h2, paper_speed = _tail([])
    h2, speed = _tail(['policy.encroach="expected"', "policy.hold_distance=0.005"])
    assert paper_speed > 1e-2  # the paper's rule still switches and moves at the end
    assert speed < 1e-5  # every robot has stopped
    assert h2 < paper_h2
