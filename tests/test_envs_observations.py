"""The environments' observations equal the plain build from their definitions
(tests/envs_reference.py), component by component and to the bit, at every step of real
episodes: 3, 12 and 100 robots, sensors on a grid and at random, a radius, faults."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("gymnasium")

from envs_reference import plain_observation

from masnet_mj.envs import CoverageEnv
from masnet_mj.envs.observations import COMPONENTS

pytestmark = pytest.mark.filterwarnings("ignore:.*infinity.*:UserWarning")

FAULTS = (
    'faults=[{kind="robot_fails", time=0.06, robot=1}, {kind="robot_joins", time=0.1, robot=4}]'
)

CASES = {
    "12 robots, grid": ("paper-static-cvt", [], {}),
    "3 robots, more slots than robots, a radius": (
        "paper-static-cvt",
        ["robots.count=3"],
        {"neighbours": 6, "map_cells": 5, "comm_radius": 0.12},
    ),
    "12 robots, random sensors": (
        "paper-static-consensus",
        ["sensors.layout=random", "sensors.count=3000"],
        {"neighbours": 4, "map_side": 0.6},
    ),
    "12 robots, faults, a radius": ("paper-static-cvt", [FAULTS], {"comm_radius": 0.3}),
    "100 robots, grid": ("swarm-100", [], {"neighbours": 8}),
}


def assert_observation_is_the_plain_one(env: CoverageEnv, observation: dict) -> None:
    core, state = env.core, env.core.state
    assert state is not None
    plain = plain_observation(
        core.sim.sensors,
        core.size,
        core.shape,
        core.eternal,
        state.positions,
        state.velocities,
        state.partition.assignment,
        state.partition.masses,
        state.readings,
    )
    assert list(observation) == list(COMPONENTS)
    for name in COMPONENTS:
        assert observation[name].dtype == np.float32, name
        np.testing.assert_array_equal(observation[name], plain[name], err_msg=name)


@pytest.mark.parametrize("case", list(CASES))
def test_observations_equal_the_plain_build_at_every_step(case):
    name, overrides, options = CASES[case]
    env = CoverageEnv(name, overrides=overrides, duration=0.2, **options)
    observation, _ = env.reset(seed=3)
    assert_observation_is_the_plain_one(env, observation)
    rng = np.random.default_rng(5)
    centroids = True
    for _ in range(6):
        state = env.core.state
        assert state is not None
        # Alternately the cells' centroids (the robots spread) and random targets (they cross).
        targets = (
            state.partition.centroids
            if centroids
            else rng.uniform(0, env.core.size, (env.core.n, 2))
        )
        observation, *_ = env.step(targets)
        assert_observation_is_the_plain_one(env, observation)
        centroids = not centroids
