"""The learning environments: the ecosystems' own conformance suites, and what an episode means
(an agent acting as Algorithm 1 is Algorithm 1, rewards add up to the H1 removed)."""

from __future__ import annotations

import ctypes.util
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium")
pytest.importorskip("pettingzoo")

from gymnasium.utils.env_checker import check_env  # noqa: E402
from pettingzoo.test import parallel_api_test, parallel_seed_test  # noqa: E402

from masnet_mj.envs import ENV_ID, CoverageEnv, parallel_env  # noqa: E402
from masnet_mj.scenario import load_scenario, resolve_scenario  # noqa: E402
from masnet_mj.simulation import Simulation  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
pytestmark = pytest.mark.filterwarnings("ignore:.*infinity.*:UserWarning")


def test_gymnasiums_checker_passes():
    env = gymnasium.make(ENV_ID, scenario="paper-static-consensus", duration=0.4)
    # The render check needs an OpenGL context: test_render_draws_the_frame_with_the_cells.
    check_env(env.unwrapped, skip_render_check=True)


def test_pettingzoos_parallel_api_and_seed_tests_pass():
    parallel_api_test(parallel_env(scenario="paper-static-cvt", duration=0.4), num_cycles=25)
    parallel_seed_test(lambda: parallel_env(scenario="paper-static-cvt", duration=0.4))


def test_gymnasium_finds_the_environment_by_its_module_prefix():
    # A new interpreter that never imports masnet_mj.envs: gymnasium imports it for the id.
    env_id = f"masnet_mj.envs:{ENV_ID}"
    code = f"import gymnasium; e = gymnasium.make({env_id!r}, duration=0.1); print(type(e.unwrapped).__name__)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "CoverageEnv"


@pytest.mark.parametrize("name", ["paper-static-cvt", "neutralize-corner"])
def test_an_agent_that_acts_as_algorithm_1_is_algorithm_1(name):
    env = CoverageEnv(name, duration=3.0)
    env.reset()
    steps, done = 0, False
    while not done:
        centroids = env.core.state.partition.centroids
        _, _, terminated, truncated, _ = env.step(centroids)
        steps, done = steps + 1, terminated or truncated
    scenario = load_scenario(resolve_scenario(name), ["policy.algorithm=cvt"], duration=3.0)
    cvt = Simulation(scenario).run()
    acted = env.core.sim.result()
    np.testing.assert_array_equal(acted.h1, cvt.h1)
    np.testing.assert_array_equal(acted.h2, cvt.h2)
    np.testing.assert_array_equal(acted.positions_final, cvt.positions_final)
    assert steps == scenario.n_ticks and truncated and not terminated


def test_the_returns_add_up_to_the_share_of_h1_removed():
    env = CoverageEnv("paper-static-cvt", duration=2.0)
    env.reset(seed=4)
    h1_start = env.core.state.h1
    total, done = 0.0, False
    rng = np.random.default_rng(0)
    while not done:
        _, reward, terminated, truncated, info = env.step(rng.uniform(0, 1, (12, 2)))
        total, done = total + reward, terminated or truncated
    assert total == pytest.approx((h1_start - info["h1"]) / h1_start, rel=1e-12)


def test_a_seed_gives_the_same_episode_and_another_seed_another():
    def episode(seed):
        env = CoverageEnv("paper-static-consensus", duration=0.5)
        observation, _ = env.reset(seed=seed)
        env.action_space.seed(seed)
        rewards = [env.step(env.action_space.sample())[1] for _ in range(10)]
        return observation["position"], rewards

    a, b, c = episode(3), episode(3), episode(4)
    np.testing.assert_array_equal(a[0], b[0])
    assert a[1] == b[1]
    assert not np.array_equal(a[0], c[0])


def test_observations_lie_in_their_space_at_the_start_and_at_the_end():
    env = CoverageEnv("paper-dynamic-consensus", duration=1.0, neighbours=3, map_cells=5)
    observation, _ = env.reset(seed=1)
    assert env.observation_space.contains(observation)
    assert observation["local_map"].shape == (12, 5, 5)
    done = False
    while not done:
        observation, _, terminated, truncated, _ = env.step(env.action_space.sample())
        done = terminated or truncated
    assert env.observation_space.contains(observation)


def test_neighbours_are_nearest_first_and_within_the_radius():
    env = CoverageEnv("paper-static-consensus", duration=0.2, neighbours=4, comm_radius=0.05)
    observation, _ = env.reset(seed=0)
    distance = np.linalg.norm(observation["neighbours"], axis=-1)
    mask = observation["neighbour_mask"].astype(bool)
    assert mask.any() and np.all(distance[mask] <= 0.05 + 1e-6)
    assert np.all(distance[~mask] == 0.0)
    heard = np.where(mask, distance, np.inf)
    np.testing.assert_array_equal(np.sort(heard, axis=1), heard)  # nearest first


def test_a_failed_robot_leaves_the_parallel_env_and_a_late_one_joins():
    overrides = [
        'faults=[{kind="robot_fails", time=0.1, robot=2}, {kind="robot_joins", time=0.2, robot=5}]'
    ]
    env = parallel_env(scenario="paper-static-cvt", overrides=overrides, duration=0.4)
    env.reset(seed=0)
    assert "robot_5" not in env.agents and "robot_2" in env.agents
    seen_leave = seen_join = False
    while env.agents:
        acting = list(env.agents)
        actions = {a: env.action_space(a).sample() for a in acting}
        _, _, terminations, _, _ = env.step(actions)
        if "robot_2" in acting and terminations["robot_2"]:
            seen_leave = "robot_2" not in env.agents
        seen_join = seen_join or "robot_5" in env.agents
    assert seen_leave and seen_join


def test_safety_off_lets_actions_through_as_they_are():
    assert CoverageEnv("paper-static-cvt", safety=False).core.sim.scenario.safety.mode == "none"
    assert CoverageEnv("paper-static-cvt").core.sim.scenario.safety.mode == "mink"


@pytest.mark.skipif(not ctypes.util.find_library("OSMesa"), reason="no OSMesa (libosmesa6)")
def test_render_draws_the_frame_with_the_cells(tmp_path):
    # A process of its own: MuJoCo's GL backend is chosen before MuJoCo is first imported.
    code = textwrap.dedent(
        f"""
        import gymnasium, numpy as np
        from gymnasium.utils.env_checker import check_env
        import masnet_mj.envs
        env = gymnasium.make({ENV_ID!r}, duration=0.2, render_mode="rgb_array", render_size=120)
        check_env(env.unwrapped)
        env.reset(seed=0)
        frame = env.render()
        env.close()
        assert frame.shape == (120, 120, 3) and frame.dtype == np.uint8
        # the cells' outlines are drawn in near-black over the light floor
        print(int((frame.sum(axis=2) < 120).sum()))
        """
    )
    environ = {**os.environ, "MUJOCO_GL": "osmesa"}
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env=environ, check=True
    )
    assert int(out.stdout.strip().splitlines()[-1]) > 100


def test_the_documented_example_runs_as_a_saved_file(tmp_path):
    import re

    text = (ROOT / "docs" / "learning.md").read_text()
    (example,) = re.findall(r"```python\n(.*?)```", text, re.S)[:1]
    script = tmp_path / "example.py"
    script.write_text(example)
    out = subprocess.run(
        [sys.executable, str(script)], capture_output=True, text=True, cwd=tmp_path, check=True
    )
    h1, status = out.stdout.split()
    assert float(h1) > 0 and status in ("running", "complete")


@pytest.mark.parametrize("grid", [(100, 100), (40, 250)])
def test_local_maps_on_a_grid_equal_the_kd_tree_reference(grid):
    from scipy.spatial import cKDTree

    from masnet_mj.envs.observations import ObservationShape, Observer
    from masnet_mj.placement import grid_sensors

    sensors = grid_sensors(*grid, size=1.0)
    rng = np.random.default_rng(7)
    readings = rng.uniform(0, 1, len(sensors))
    robots = rng.uniform(0, 1, (30, 2))
    fast = Observer(sensors, 1.0, ObservationShape(map_cells=9, map_side=0.3))
    assert fast._grid is not None  # the grid path
    reference = Observer(sensors, 1.0, ObservationShape(map_cells=9, map_side=0.3))
    reference._grid, reference._tree = None, cKDTree(sensors)  # the KD-tree path
    np.testing.assert_array_equal(
        fast.local_maps(robots, readings), reference.local_maps(robots, readings)
    )
