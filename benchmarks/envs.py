"""Throughput of the learning environments (issue 25): steps per second and where they go.

    python benchmarks/envs.py            # 12 and 100 robots, the vector forms; ~2 minutes
    python benchmarks/envs.py --quick    # fewer steps

Prints ONE JSON object on stdout. For each scenario: the env's steps per second with CVT
targets as the actions (median of ``repeats`` episodes, CPU time of this process), the same
ticks driven by ``Simulation.step()`` with the scenario's own CVT policy (the ratio
``env_over_simulation_step`` is the env's cost per tick over the simulation's), and the share
of an env step in MuJoCo's physics (``World.step``), the safety layer (``filter``) and the
observation build. ``vector``: gymnasium's SyncVectorEnv and AsyncVectorEnv (2 workers) of
``paper-static-cvt`` environments, steps per second summed over the copies (wall time: the
async copies run in other processes).
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from collections import defaultdict
from collections.abc import Callable
from typing import Any

import numpy as np

from masnet_mj.envs import ENV_ID, CoverageEnv
from masnet_mj.scenario import load_scenario, resolve_scenario
from masnet_mj.simulation import Simulation


def _timed(spent: dict[str, float], name: str, function: Callable[..., Any]) -> Callable:
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        started = time.process_time()
        try:
            return function(*args, **kwargs)
        finally:
            spent[name] += time.process_time() - started

    return wrapper


def env_episode(env: CoverageEnv) -> tuple[float, int]:
    """CPU seconds and steps of one episode with CVT targets as the actions."""
    env.reset(seed=0)
    steps, done = 0, False
    started = time.process_time()
    while not done:
        assert env.core.state is not None
        *_, terminated, truncated, _ = env.step(env.core.state.partition.centroids)
        steps, done = steps + 1, terminated or truncated
    return time.process_time() - started, steps


def simulation_episode(sim: Simulation) -> tuple[float, int]:
    sim.reset()
    steps = 0
    started = time.process_time()
    while not sim.done:
        sim.step()
        steps += 1
    return time.process_time() - started, steps


def measure(name: str, duration: float, repeats: int) -> dict[str, Any]:
    env = CoverageEnv(name, duration=duration, overrides=["policy.algorithm=cvt"])
    scenario = load_scenario(resolve_scenario(name), ["policy.algorithm=cvt"], duration=duration)
    sim = Simulation(scenario)
    env_times, sim_times = [], []
    for _ in range(repeats):  # alternately, so that a drift of the machine hits both
        seconds, steps = env_episode(env)
        env_times.append(seconds / steps)
        seconds, steps = simulation_episode(sim)
        sim_times.append(seconds / steps)
    spent: dict[str, float] = defaultdict(float)
    world, safety, core = env.core.sim.world, env.core.sim.safety, env.core
    world.step = _timed(spent, "mujoco", world.step)  # type: ignore[method-assign]
    safety.filter = _timed(spent, "safety", safety.filter)  # type: ignore[method-assign]
    core.observe = _timed(spent, "observation", core.observe)  # type: ignore[method-assign]
    total, steps = env_episode(env)
    env_step, sim_step = statistics.median(env_times), statistics.median(sim_times)
    return {
        "robots": scenario.robots.count,
        "sensors": len(sim.sensors),
        "env_steps_per_s": round(1.0 / env_step, 1),
        "env_step_ms": round(env_step * 1e3, 3),
        "simulation_step_ms": round(sim_step * 1e3, 3),
        "env_over_simulation_step": round(env_step / sim_step, 2),
        "share": {k: round(v / total, 3) for k, v in sorted(spent.items())},
    }


def vector(copies: int, steps: int) -> dict[str, float]:
    import gymnasium

    out = {}
    for kind in ("sync", "async"):
        make = gymnasium.make_vec if hasattr(gymnasium, "make_vec") else None
        assert make is not None
        envs = make(ENV_ID, num_envs=copies, vectorization_mode=kind, duration=2.0)
        envs.reset(seed=0)
        envs.action_space.seed(0)
        started = time.perf_counter()
        for _ in range(steps):
            envs.step(envs.action_space.sample())
        out[f"{kind}_steps_per_s"] = round(copies * steps / (time.perf_counter() - started), 1)
        envs.close()
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer steps")
    args = parser.parse_args()
    repeats = 3 if args.quick else 5
    figures = {
        "paper-static-cvt": measure("paper-static-cvt", 4.0, repeats),
        "swarm-100": measure("swarm-100", 1.0 if args.quick else 2.0, repeats),
        "vector_paper_static_cvt_2_copies": vector(2, 100 if args.quick else 300),
    }
    print(json.dumps(figures, indent=2))


if __name__ == "__main__":
    np.seterr(all="ignore")
    main()
