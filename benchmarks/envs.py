"""Throughput of the learning environments (issue 25): the env step against Simulation.step().

    python benchmarks/envs.py            # 12 and 100 robots, the vector forms; ~2 minutes
    python benchmarks/envs.py --quick    # fewer rounds and steps

Prints ONE JSON object on stdout. ``paper-static-cvt`` (12 robots) and ``swarm-100`` (100) are
measured side by side in one run: every round runs, for each, one env episode with CVT targets
as the actions and one episode of the same ticks driven by ``Simulation.step()`` with the
scenario's own CVT policy, so a drift of the machine hits all four; the figures are the medians
over the rounds of the CPU time per step of this process. ``env_over_simulation_step`` is the
median over the rounds of the env's cost per tick over the simulation's.

``parts``: one more episode of each, every stage timed by wrapping it: MuJoCo's physics
(``World.step``), the safety layer (``filter``), the partition (``PartitionTracker.update``),
and in the env the observation build, per step [ms] and as a share of the step; the rest of a
step is the loop's own (sensing, metrics, the series). ``vector``: gymnasium's SyncVectorEnv
and AsyncVectorEnv (2 workers) of ``paper-static-cvt`` environments, steps per second summed
over the copies (wall time: the async copies run in other processes). ``machine``: the
processor, the cores and the load average when the run started and ended.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import time
from collections import defaultdict
from collections.abc import Callable
from typing import Any

import numpy as np

from masnet_mj.envs import ENV_ID, CoverageEnv
from masnet_mj.scenario import load_scenario, resolve_scenario
from masnet_mj.simulation import Simulation

#: The scenarios side by side and their episode lengths [s] (full run, --quick).
SCENARIOS = {"paper-static-cvt": (4.0, 2.0), "swarm-100": (2.0, 1.0)}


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
    """CPU seconds and steps of one episode of ``Simulation.step()``."""
    sim.reset()
    steps = 0
    started = time.process_time()
    while not sim.done:
        sim.step()
        steps += 1
    return time.process_time() - started, steps


def _instrument(sim: Simulation, spent: dict[str, float]) -> None:
    """Time the loop's stages of ``sim`` into ``spent`` (on its objects: one episode's run)."""
    world, safety = sim.world, sim.safety
    world.step = _timed(spent, "mujoco", world.step)  # type: ignore[method-assign]
    safety.filter = _timed(spent, "safety", safety.filter)  # type: ignore[method-assign]
    start = sim._start

    def start_timed(*args: Any, **kwargs: Any) -> Any:
        episode = start(*args, **kwargs)
        tracker = episode.tracker
        tracker.update = _timed(spent, "partition", tracker.update)  # type: ignore[method-assign]
        return episode

    sim._start = start_timed  # type: ignore[method-assign]


def _parts(spent: dict[str, float], total: float, steps: int) -> dict[str, dict[str, float]]:
    return {
        name: {"ms": round(seconds / steps * 1e3, 3), "share": round(seconds / total, 3)}
        for name, seconds in sorted(spent.items())
    }


def parts(env: CoverageEnv, sim: Simulation) -> dict[str, Any]:
    """Per-stage times of one env episode and one simulation episode (wrapped, so slower)."""
    spent_env: dict[str, float] = defaultdict(float)
    _instrument(env.core.sim, spent_env)
    core = env.core
    core.observe = _timed(spent_env, "observation", core.observe)  # type: ignore[method-assign]
    total_env, steps_env = env_episode(env)
    spent_sim: dict[str, float] = defaultdict(float)
    _instrument(sim, spent_sim)
    total_sim, steps_sim = simulation_episode(sim)
    return {
        "env": _parts(spent_env, total_env, steps_env),
        "simulation": _parts(spent_sim, total_sim, steps_sim),
    }


def measure(rounds: int, quick: bool) -> dict[str, Any]:
    """Both scenarios, side by side: medians over alternate rounds, then the parts."""
    pairs = {}
    for name, durations in SCENARIOS.items():
        duration = durations[1] if quick else durations[0]
        overrides = ["policy.algorithm=cvt"]
        env = CoverageEnv(name, duration=duration, overrides=overrides)
        scenario = load_scenario(resolve_scenario(name), overrides, duration=duration)
        pairs[name] = (env, Simulation(scenario))
    env_times: dict[str, list[float]] = defaultdict(list)
    sim_times: dict[str, list[float]] = defaultdict(list)
    for _ in range(rounds):
        for name, (env, sim) in pairs.items():
            seconds, steps = env_episode(env)
            env_times[name].append(seconds / steps)
            seconds, steps = simulation_episode(sim)
            sim_times[name].append(seconds / steps)
    figures = {}
    for name, (env, sim) in pairs.items():
        env_step = statistics.median(env_times[name])
        sim_step = statistics.median(sim_times[name])
        ratios = [e / s for e, s in zip(env_times[name], sim_times[name], strict=True)]
        figures[name] = {
            "robots": sim.scenario.robots.count,
            "sensors": len(sim.sensors),
            "env_steps_per_s": round(1.0 / env_step, 1),
            "env_step_ms": round(env_step * 1e3, 3),
            "simulation_step_ms": round(sim_step * 1e3, 3),
            "env_over_simulation_step": round(statistics.median(ratios), 3),
            "ratio_range": [round(min(ratios), 3), round(max(ratios), 3)],
            "parts": parts(env, sim),
        }
    return figures


def vector(copies: int, steps: int) -> dict[str, float]:
    import gymnasium

    out = {}
    for kind in ("sync", "async"):
        envs = gymnasium.make_vec(ENV_ID, num_envs=copies, vectorization_mode=kind, duration=2.0)
        envs.reset(seed=0)
        envs.action_space.seed(0)
        started = time.perf_counter()
        for _ in range(steps):
            envs.step(envs.action_space.sample())
        out[f"{kind}_steps_per_s"] = round(copies * steps / (time.perf_counter() - started), 1)
        envs.close()
    return out


def machine() -> dict[str, Any]:
    processor = platform.processor()
    try:
        with open("/proc/cpuinfo") as cpuinfo:
            names = [line.split(":", 1)[1].strip() for line in cpuinfo if "model name" in line]
        processor = names[0] if names else processor
    except OSError:
        pass
    return {
        "processor": processor,
        "cores": os.cpu_count(),
        "python": platform.python_version(),
        "numpy": np.__version__,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer rounds and steps")
    parser.add_argument("--no-vector", action="store_true", help="skip the vector forms")
    args = parser.parse_args()
    load_before = os.getloadavg()
    figures: dict[str, Any] = {"machine": machine()}
    figures.update(measure(3 if args.quick else 7, args.quick))
    if not args.no_vector:
        figures["vector_paper_static_cvt_2_copies"] = vector(2, 100 if args.quick else 300)
    figures["machine"]["load_average"] = {
        "start": [round(x, 2) for x in load_before],
        "end": [round(x, 2) for x in os.getloadavg()],
    }
    print(json.dumps(figures, indent=2))


if __name__ == "__main__":
    np.seterr(all="ignore")
    main()
