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
    "100 robots, random sensors, a radius": (
        "swarm-100",
        ["sensors.layout=random", "sensors.count=20000"],
        {"neighbours": 3, "comm_radius": 0.25},
    ),
    "12 robots, no neighbour slots": ("paper-static-cvt", [], {"neighbours": 0}),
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


@pytest.mark.parametrize("name", ["paper-static-cvt", "swarm-100"])
def test_observing_a_tick_equals_observing_its_listed_links(name):
    # observe_tick builds the links' matrix from the border sensors; observe() is handed the
    # pairs (examples/learned_cvt.py does so): the same observation.
    env = CoverageEnv(name, duration=0.2)
    env.reset(seed=1)
    for _ in range(3):
        observation, *_ = env.step(env.core.state.partition.centroids)
    core, state = env.core, env.core.state
    links = np.concatenate(
        [core.eternal, core.observer.bordering(state.positions, state.partition.assignment)]
    )
    listed = core.observer.observe(
        state.positions, state.velocities, state.partition.masses, state.readings, links
    )
    for component in COMPONENTS:
        np.testing.assert_array_equal(observation[component], listed[component])


def test_an_observer_refuses_links_beyond_its_robots_and_other_robot_counts():
    from masnet_mj.envs.observations import ObservationShape, Observer
    from masnet_mj.placement import grid_sensors

    sensors = grid_sensors(10, 10, size=1.0)
    with pytest.raises(ValueError, match=r"^eternal links name robot 3, but robots = 3$"):
        Observer(sensors, 1.0, ObservationShape(), eternal=np.array([[0, 3]]), robots=3)
    observer = Observer(sensors, 1.0, ObservationShape(), eternal=np.array([[0, 2]]), robots=3)
    message = r"^observe_tick: 2 robots, but the observer was built for 3$"
    with pytest.raises(ValueError, match=message):
        observer.observe_tick(
            np.zeros((2, 2)), np.zeros((2, 2)), np.zeros(100, int), np.zeros(2), np.zeros(100)
        )


@pytest.mark.parametrize("robots", [3, 12, 100])
@pytest.mark.parametrize("radius", [float("inf"), 0.3])
def test_a_diverged_robot_is_nobodys_neighbour_and_sees_an_empty_map(robots, radius):
    from masnet_mj.envs.observations import ObservationShape, Observer
    from masnet_mj.placement import grid_sensors

    rng = np.random.default_rng(robots)
    sensors = grid_sensors(60, 60, size=1.0)
    positions = rng.uniform(0, 1, (robots, 2))
    # Each sensor's nearest robot, then robot 1 diverges (a NaN position, as a run can end).
    gaps = np.linalg.norm(sensors[:, None, :] - positions[None, :, :], axis=2)
    assignment = np.argmin(gaps, axis=1)
    positions[1] = np.nan
    eternal = np.array([[0, 1], [1, 2], [0, 2]])
    shape = ObservationShape(neighbours=4, map_cells=6, map_side=0.4, comm_radius=radius)
    observer = Observer(sensors, 1.0, shape, eternal=eternal, robots=robots)
    workloads, readings = rng.uniform(0, 1, robots), rng.uniform(0, 1, len(sensors))
    velocities = rng.normal(size=(robots, 2))
    fast = observer.observe_tick(positions, velocities, assignment, workloads, readings)
    plain = plain_observation(
        sensors, 1.0, shape, eternal, positions, velocities, assignment, workloads, readings
    )
    for name in COMPONENTS:
        np.testing.assert_array_equal(fast[name], plain[name], err_msg=name)
    assert not fast["local_map"][1].any() and not fast["neighbour_mask"][1].any()
