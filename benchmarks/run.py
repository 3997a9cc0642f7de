"""Benchmarks of masnet-mj: how fast the product is and how its cost grows.

    python benchmarks/run.py            # the figures of the README, a few minutes
    python benchmarks/run.py --quick    # fewer repeats and ticks, about a minute

Prints ONE JSON object on stdout (progress goes to stderr):

- ``control_tick_ms``: sense + partition + policy per control tick, for 12 robots x 10^4
  sensors, 100 x 10^5 and 1000 x 10^6 (grids of sensors, the paper's four static plumes),
  median over ticks while the robots move and cells change every tick. The paper's 12 robots
  replay the positions of their own ``paper-static-cvt`` run, first 250 ticks (5 s, when they
  move most). 100 and 1000 robots start uniformly over the arena and move as point masses under
  the scenario's PD law, force limit and reference speed cap (1000 hulls would not fit in the
  arena); medians over 100 and 40 ticks. ``control_tick_detail`` adds the 90th percentile, the
  first (cold) tick, the sensors re-decided per tick, the median over the whole 40 s run for 12
  robots, and the same ticks with moving sources (readings recomputed, cell sums redone).
- ``physics_step_us``: a bare ``mj_step`` of the 12-robot paper scene.
- ``realtime_factor``: simulated seconds per wall second of ``paper-static-cvt`` as shipped
  (with its mink safety layer), headless, no observer (median over repeats; the world's build
  is not counted, the run's own set-up is). ``run_detail`` repeats it with ``safety.mode =
  "none"``.
- ``overhead_ratio``: that run's wall time over a bare loop of the same number of ``mj_step``
  calls, measured alternately with it. ``run_detail`` also gives both figures on the process's
  CPU clock (``cpu``), steadier when other processes share the cores.
- ``swarm_loop`` (with ``--swarm``): the full loop's time per control tick by stage at 12,
  100, 300 and 1000 robots, and each configuration's peak memory, from
  ``benchmarks/swarm_loop.py`` (one subprocess per configuration; about ten minutes).
- ``exact_vs_discrete_ratio``: wall time of ``cvt-exact`` over ``cvt`` on ``paper-static-cvt``,
  run alternately in this process, and the mean distance between their final positions.

Medians of repeats measured side by side: the machine may be shared and noisy; ``machine``
records the load average at the start and end.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path

import mujoco
import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))  # the checkout's package first, whatever is installed

import swarm_loop  # noqa: E402  (benchmarks/, this script's folder)

from masnet_mj import control  # noqa: E402
from masnet_mj.field import sensor_readings  # noqa: E402
from masnet_mj.partition import PartitionTracker  # noqa: E402
from masnet_mj.placement import grid_sensors  # noqa: E402
from masnet_mj.policies import cvt_targets  # noqa: E402
from masnet_mj.scenario import ROBOT_RADIUS, Scenario, load_scenario  # noqa: E402
from masnet_mj.simulation import Simulation  # noqa: E402

PAPER_CVT = ROOT / "scenarios" / "paper-static-cvt.toml"

Clock = Callable[[], float]

# (label, robots, sensor grid)
SIZES = (("12x1e4", 12, (100, 100)), ("100x1e5", 100, (400, 250)), ("1000x1e6", 1000, (1000, 1000)))


def log(message: str) -> None:
    print(message, file=sys.stderr, flush=True)


def percentile(values: list[float], q: float) -> float:
    return float(np.percentile(values, q))


# --------------------------------------------------------------------------------------------
# Control ticks: sense + partition + policy, on a swarm that moves as in a run.


class PointMassSwarm:
    """Robots as point masses under the scenario's PD law, force limit and physics step.

    What MuJoCo does without contacts (semi-implicit Euler at the physics step, the joint range
    as a wall), with each velocity component capped at ``safety.max_speed`` as the scenario's
    mink layer caps its references; so that the tick benchmark can have 1000 robots, which do
    not fit in the arena as hulls.
    """

    def __init__(self, start: np.ndarray, scenario: Scenario, mass: float) -> None:
        self.positions = start.astype(float).copy()
        self.velocities = np.zeros_like(self.positions)
        self.c = scenario.control
        self.max_speed = scenario.safety.max_speed if scenario.safety.mode != "none" else np.inf
        self.mass = mass

    def step(self, targets: np.ndarray) -> None:
        force = control.pd_force(
            self.positions, self.velocities, targets, 0.0, self.c.kp, self.c.kd, self.mass,
            self.c.force_limit,
        )  # fmt: skip
        lo, hi = ROBOT_RADIUS, 1.0 - ROBOT_RADIUS
        for _ in range(self.c.substeps):
            self.velocities += force / self.mass * self.c.timestep
            np.clip(self.velocities, -self.max_speed, self.max_speed, out=self.velocities)
            self.positions += self.velocities * self.c.timestep
            outside = (self.positions < lo) | (self.positions > hi)
            self.positions = np.clip(self.positions, lo, hi)
            self.velocities[outside] = 0.0


class Replay:
    """The robot positions of a recorded run, one tick per step; the targets are ignored."""

    def __init__(self, positions: np.ndarray) -> None:
        self.recorded = positions
        self.tick = 0

    @property
    def positions(self) -> np.ndarray:
        return self.recorded[min(self.tick, len(self.recorded) - 1)]

    def step(self, targets: np.ndarray) -> None:
        self.tick += 1


def paper_trajectory(scenario: Scenario) -> np.ndarray:
    """Robot positions at every control tick of a run. Shape (ticks + 1, n, 2)."""
    positions: list[np.ndarray] = []
    Simulation(scenario).run(observers=[lambda state: positions.append(state.positions)])
    return np.array(positions)


def bench_ticks(
    robots: PointMassSwarm | Replay,
    grid: tuple[int, int],
    ticks: int,
    moving: bool,
    run_ticks: int = 0,
) -> dict:
    """Time ``ticks`` control ticks after the first (cold) one, and ``run_ticks`` in all.

    One tick is what the simulation does between reading the robots and the safety layer:
    sense (static readings are read once, before the ticks), partition, policy.
    """
    scenario = load_scenario(PAPER_CVT)
    sensors = grid_sensors(*grid)
    sources = np.array(scenario.sources.positions)
    amplitudes = np.array(scenario.source_amplitudes())
    decays = np.array(scenario.source_decays())
    s0 = scenario.field.threshold
    cell_area = 1.0 / len(sensors)
    rng = np.random.default_rng(0)

    setup = time.perf_counter()
    static = None if moving else sensor_readings(sensors, sources, amplitudes, decays, s0)
    tracker = PartitionTracker(sensors, cell_area, static_readings=static)
    setup = time.perf_counter() - setup

    times, redecided = [], []
    for _ in range(max(ticks, run_ticks) + 1):
        if moving:  # the sources wander a little each tick, so every reading changes
            sources = np.clip(sources + rng.normal(0.0, 0.002, sources.shape), 0.1, 0.9)
        positions = robots.positions
        started = time.perf_counter()
        # --- the tick: sense, partition, policy ---
        if moving:
            readings = sensor_readings(sensors, sources, amplitudes, decays, s0)
            part = tracker.update(positions, readings)
        else:
            part = tracker.update(positions)
        targets = cvt_targets(part.centroids)
        # ---
        times.append((time.perf_counter() - started) * 1e3)
        redecided.append(tracker.last_redecided)
        robots.step(targets.positions)
    steady = times[1 : ticks + 1]
    out: dict[str, object] = {
        "median": statistics.median(steady),
        "p90": percentile(steady, 90),
        "cold_ms": times[0],
        "setup_ms": setup * 1e3,
        "ticks": ticks,
        "redecided_median": int(statistics.median(redecided[1 : ticks + 1])),
        "sensors": len(sensors),
        "robots": len(positions),
    }
    if run_ticks:
        out["whole_run"] = {"median": statistics.median(times[1:]), "ticks": run_ticks}
    return out


def tick_benchmarks(tick_counts: dict[str, int], repeats: dict[str, int], whole_run: bool) -> dict:
    scenario = load_scenario(PAPER_CVT)
    log("control ticks: recording paper-static-cvt's trajectory ...")
    trajectory = paper_trajectory(scenario)
    report = {}
    for label, n, grid in SIZES:
        log(f"control ticks {label} ...")

        def source(n: int = n) -> PointMassSwarm | Replay:
            if n == scenario.robots.count:
                return Replay(trajectory)  # the paper's 12 robots: their own run, replayed
            start = np.random.default_rng(n).uniform(0.05, 0.95, (n, 2))
            return PointMassSwarm(start, scenario, mass=0.1)

        ticks = tick_counts[label]
        whole = len(trajectory) - 1 if whole_run and n == scenario.robots.count else 0
        # The same ticks again from a fresh tracker, an odd number of times: the repeat with
        # the middle median reports, so one burst of load on a shared machine does not.
        runs = [
            bench_ticks(source(), grid, ticks, moving=False, run_ticks=whole)
            for _ in range(repeats[label])
        ]
        detail = {**sorted(runs, key=lambda r: r["median"])[len(runs) // 2], "repeats": len(runs)}
        if whole:
            detail["whole_run"] = {
                "median": statistics.median(r["whole_run"]["median"] for r in runs),
                "ticks": whole,
            }
        moving = bench_ticks(source(), grid, max(5, ticks // 5), moving=True)
        detail["moving_sources"] = {k: moving[k] for k in ("median", "p90", "ticks")}
        report[label] = detail
    return report


# --------------------------------------------------------------------------------------------
# Whole runs against bare physics.


def bare_physics_s(scenario: Scenario, steps: int, clock: Clock = time.perf_counter) -> float:
    """Time of ``steps`` bare mj_step calls on the scenario's world, from its start."""
    world = Simulation(scenario).world
    model, data = world.model, world.data
    started = clock()
    for _ in range(steps):
        mujoco.mj_step(model, data)
    return clock() - started


def run_wall_s(scenario: Scenario, clock: Clock = time.perf_counter) -> tuple[float, np.ndarray]:
    """Time of Simulation.run() (the world's build excluded) and the final positions."""
    sim = Simulation(scenario)
    started = clock()
    result = sim.run()
    return clock() - started, result.positions_final


def bench_physics_step_us(repeats: int, steps: int = 10_000) -> float:
    scenario = load_scenario(PAPER_CVT)
    return statistics.median(bare_physics_s(scenario, steps) / steps * 1e6 for _ in range(repeats))


def bench_realtime(repeats: int, overrides: tuple[str, ...] = ()) -> dict:
    """Wall-clock figures, and the same on the process's CPU clock (``cpu``): on a shared
    machine the CPU clock leaves out the time other processes hold the core."""
    scenario = load_scenario(PAPER_CVT, list(overrides))
    steps = scenario.n_ticks * scenario.control.substeps
    clocks = {"wall": time.perf_counter, "cpu": time.process_time}
    runs: dict[str, list[float]] = {name: [] for name in clocks}
    bare: dict[str, list[float]] = {name: [] for name in clocks}
    for _ in range(repeats):  # alternate, so drifts in the machine's load hit both alike
        for name, clock in clocks.items():
            runs[name].append(run_wall_s(scenario, clock)[0])
            bare[name].append(bare_physics_s(scenario, steps, clock))
    run, physics = statistics.median(runs["wall"]), statistics.median(bare["wall"])
    cpu_run, cpu_physics = statistics.median(runs["cpu"]), statistics.median(bare["cpu"])
    return {
        "realtime_factor": scenario.duration / run,
        "overhead_ratio": run / physics,
        "run_wall_s": run,
        "bare_physics_wall_s": physics,
        "cpu": {
            "realtime_factor": scenario.duration / cpu_run,
            "overhead_ratio": cpu_run / cpu_physics,
            "run_s": cpu_run,
            "bare_physics_s": cpu_physics,
        },
        "physics_steps": steps,
        "safety": scenario.safety.mode,
    }


def bench_exact(repeats: int) -> dict:
    cvt = load_scenario(PAPER_CVT)
    exact = load_scenario(PAPER_CVT, ["policy.algorithm=cvt-exact"])
    cvt_walls, exact_walls = [], []
    for _ in range(repeats):
        wall, cvt_final = run_wall_s(cvt)
        cvt_walls.append(wall)
        wall, exact_final = run_wall_s(exact)
        exact_walls.append(wall)
    a, b = statistics.median(cvt_walls), statistics.median(exact_walls)
    return {
        "time_ratio": b / a,
        "cvt_wall_s": a,
        "cvt_exact_wall_s": b,
        "mean_final_distance": float(np.linalg.norm(exact_final - cvt_final, axis=1).mean()),
    }


# --------------------------------------------------------------------------------------------


def machine() -> dict:
    model = "unknown"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return {
        "nproc": os.cpu_count(),
        "cpu": model,
        "python": platform.python_version(),
        "numpy": np.__version__,
        "mujoco": mujoco.__version__,
        "loadavg_start": list(os.getloadavg()),
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="fewer repeats and ticks")
    parser.add_argument("--repeats", type=int, help="repeats of each whole run (default 5, 1)")
    parser.add_argument("--swarm", action="store_true", help="also the loop at swarm scale")
    args = parser.parse_args(argv)
    repeats = args.repeats or (1 if args.quick else 5)
    tick_counts = {"12x1e4": 250, "100x1e5": 100, "1000x1e6": 40}
    if args.quick:
        tick_counts = {"12x1e4": 100, "100x1e5": 30, "1000x1e6": 10}

    info = machine()
    report: dict = {}
    tick_repeats = {"12x1e4": 5, "100x1e5": 3, "1000x1e6": 1}
    if args.quick:
        tick_repeats = {"12x1e4": 1, "100x1e5": 1, "1000x1e6": 1}
    details = tick_benchmarks(tick_counts, tick_repeats, whole_run=not args.quick)
    report["control_tick_ms"] = {label: d["median"] for label, d in details.items()}
    report["control_tick_detail"] = details
    log("physics step ...")
    report["physics_step_us"] = bench_physics_step_us(repeats)
    log("paper-static-cvt against bare physics ...")
    realtime = bench_realtime(repeats)
    report["realtime_factor"] = realtime["realtime_factor"]
    report["overhead_ratio"] = realtime["overhead_ratio"]
    # The same run without its safety layer (one mink IK solve per tick), to show what that
    # layer costs and what the rest of the pipeline does on its own.
    report["run_detail"] = {
        "as_shipped": realtime,
        "safety_none": bench_realtime(repeats, ("safety.mode=none",)),
    }
    log("cvt-exact against cvt ...")
    report["exact_vs_discrete_ratio"] = bench_exact(max(1, min(repeats, 3)))
    ticks = report["control_tick_ms"]
    report["goals"] = {
        "control_tick_12x1e4_le_0.2ms": ticks["12x1e4"] <= 0.2,
        "control_tick_1000x1e6_le_100ms": ticks["1000x1e6"] <= 100.0,
        "realtime_factor_ge_100": report["realtime_factor"] >= 100.0,
    }
    if args.swarm:
        log("the full loop at swarm scale ...")
        report["swarm_loop"] = swarm_loop.run_all()
        report["goals"].update(swarm_loop.goals(report["swarm_loop"]))
    info["loadavg_end"] = list(os.getloadavg())
    report["machine"] = info
    report["settings"] = {
        "repeats": repeats,
        "ticks": tick_counts,
        "tick_repeats": tick_repeats,
        "quick": args.quick,
    }
    print(json.dumps(report, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
