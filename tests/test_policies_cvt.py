"""Algorithm 1 and its exact-boundary baseline as policies."""

import numpy as np

from masnet_mj.partition import partition
from masnet_mj.policies import MODE_CVT, Observation, make_policy
from masnet_mj.policies.cvt_exact import ExactCvtPolicy
from masnet_mj.scenario import load_scenario


def _observation(scenario, robots):
    from masnet_mj.field import sensor_readings
    from masnet_mj.placement import grid_sensors

    sensors = grid_sensors(50, 50)
    sources = np.array(scenario.sources.positions)
    readings = sensor_readings(
        sensors, sources, np.full(4, 0.6), np.full(4, 10.0), scenario.field.threshold
    )
    part = partition(sensors, readings, robots, 1.0 / len(sensors))
    return Observation(robots, np.zeros_like(robots), part, sources)


def test_cvt_policy_targets_the_sensed_centroids(scenario_dir):
    scenario = load_scenario(scenario_dir / "paper-static-cvt.toml")
    robots = np.random.default_rng(3).uniform(0.1, 0.9, (12, 2))
    observation = _observation(scenario, robots)
    decision = make_policy(scenario).decide(observation, np.random.default_rng(0))
    np.testing.assert_array_equal(decision.targets.positions, observation.partition.centroids)
    assert np.all(decision.targets.modes == MODE_CVT) and decision.cells is None


def test_exact_policy_targets_lie_in_their_own_cells(scenario_dir):
    scenario = load_scenario(scenario_dir / "paper-static-cvt.toml", ["policy.algorithm=cvt-exact"])
    robots = np.random.default_rng(4).uniform(0.1, 0.9, (12, 2))
    policy = make_policy(scenario)
    assert isinstance(policy, ExactCvtPolicy)
    decision = policy.decide(_observation(scenario, robots), np.random.default_rng(0))
    assert decision.cells is not None and len(decision.cells) == 12
    for target, cell in zip(decision.targets.positions, decision.cells, strict=True):
        # inside a convex counter-clockwise polygon: left of every edge
        edges = np.roll(cell, -1, axis=0) - cell
        to_target = target - cell
        assert np.all(edges[:, 0] * to_target[:, 1] - edges[:, 1] * to_target[:, 0] >= -1e-12)
    # and close to the sensed centroids (the sensors sample the same density)
    sensed = _observation(scenario, robots).partition.centroids
    assert np.max(np.linalg.norm(decision.targets.positions - sensed, axis=1)) < 0.01


def test_cvt_policy_targets_equal_cvt_targets_and_share_only_read_only_columns(scenario_dir):
    from masnet_mj.policies import cvt_targets

    scenario = load_scenario(scenario_dir / "paper-static-cvt.toml")
    policy = make_policy(scenario)
    robots = np.random.default_rng(4).uniform(0.1, 0.9, (12, 2))
    observation = _observation(scenario, robots)
    first = policy.decide(observation, np.random.default_rng(0)).targets
    second = policy.decide(observation, np.random.default_rng(0)).targets
    expected = cvt_targets(observation.partition.centroids)
    for got, want in zip(first, expected, strict=True):
        assert got.dtype == want.dtype and got.shape == want.shape
        np.testing.assert_array_equal(got, want)
    assert first.positions is not observation.partition.centroids  # a copy, as cvt_targets
    assert first.positions is not second.positions
    for column in (first.gains, first.modes, first.leaders):
        assert not column.flags.writeable
