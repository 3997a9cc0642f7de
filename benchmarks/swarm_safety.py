"""Time per tick of the safety layer at swarm scale (grouped vs whole-scene QP), and of the
Voronoi neighbours (Delaunay vs the reference); figures in docs/swarm.md.

The safety layer is timed alone, on kinematic runs in an arena of side sqrt(n / 12) m (the
paper's density, 12 robots per m^2), each tick moving every robot by its reference step
(p += v dt). ``spread``: robots on a jittered grid (as after coverage), goals near each robot
and one robot in ten encroaching on its nearest neighbour. ``packed`` (up to ``--packed-max``
robots): robots start packed 0.05 m apart in a corner box, each heading for its own point of a
jittered grid over the arena, so that paths cross and rows bind everywhere (the worst case).
The scene is the package's (``World.build``) with the slide-joint ranges widened to the larger
arena before the layer is built (the walls stay where they are: only the safety layer runs
here, not physics). Both layers see the same trajectory (the grouped one's); the whole-scene QP
is timed only up to ``--whole-max`` robots. Prints one JSON document::

    python benchmarks/swarm_safety.py [--counts 12 50 100 300 1000] [--ticks 150]
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))  # the checkout's package, even when another copy is installed

from masnet_mj.safety import MinkSafety  # noqa: E402
from masnet_mj.voronoi import VoronoiDiagram, bounded_voronoi  # noqa: E402
from masnet_mj.world import World  # noqa: E402

HULL = 0.02
SPACING = 0.05


def swarm_layer(n: int, side: float, grouped: bool) -> MinkSafety:
    """The shipped tuning over n robots whose joint ranges span a square of this side [m]."""
    world = World.build(np.full((n, 2), 0.5), np.zeros((0, 2)))
    world.model.jnt_range[world.model.dof_jntid[world.dof_adr.ravel()]] = [HULL, side - HULL]
    return MinkSafety.for_world(
        world,
        control_period=0.02,
        max_speed=0.1,
        min_distance=0.005,
        kp=8.0,
        kd=5.0,
        solver="grouped" if grouped else "closed-form",
    )


def packed_start(n: int) -> tuple[np.ndarray, np.ndarray, float]:
    """Packed start positions, crossing goals (shapes (n, 2) [m]) and the arena side [m]."""
    rng = np.random.default_rng(n)
    side = max(1.0, float(np.sqrt(n / 12.0)))
    per_row = int(np.ceil(np.sqrt(n)))
    grid = np.stack(np.meshgrid(np.arange(per_row), np.arange(per_row)), -1).reshape(-1, 2)[:n]
    start = HULL + 0.01 + SPACING * grid + rng.uniform(-0.004, 0.004, (n, 2))
    goals = (grid[rng.permutation(n)] + 0.5) * (side / per_row)
    goals = np.clip(goals + rng.uniform(-0.05, 0.05, (n, 2)), 2 * HULL, side - 2 * HULL)
    return start, goals, side


def spread_start(n: int) -> tuple[np.ndarray, np.ndarray, float]:
    """Spread positions (a jittered grid, as after coverage), goals near each robot with one
    robot in ten encroaching on its nearest neighbour (shapes (n, 2) [m]), arena side [m]."""
    rng = np.random.default_rng(n)
    side = max(1.0, float(np.sqrt(n / 12.0)))
    per_row = int(np.ceil(np.sqrt(n)))
    grid = np.stack(np.meshgrid(np.arange(per_row), np.arange(per_row)), -1).reshape(-1, 2)[:n]
    start = (grid + 0.5 + rng.uniform(-0.3, 0.3, (n, 2))) * (side / per_row)
    goals = start + rng.normal(0.0, 0.02, (n, 2))
    encroach = rng.random(n) < 0.1
    distance = np.linalg.norm(start[:, None] - start[None], axis=-1) + 1e9 * np.eye(n)
    goals[encroach] = start[np.argmin(distance[encroach], axis=1)]
    return start, np.clip(goals, 2 * HULL, side - 2 * HULL), side


def time_safety(n: int, ticks: int, whole: bool, layout: str) -> dict[str, float | int | None]:
    """Median and p90 per-tick time [ms] of the grouped layer (and the whole-scene QP)."""
    positions, goals, side = (packed_start if layout == "packed" else spread_start)(n)
    built = time.perf_counter()
    grouped = swarm_layer(n, side, grouped=True)
    reference = swarm_layer(n, side, grouped=False) if whole else None
    build_s = time.perf_counter() - built
    gains = np.ones(n)
    times: list[float] = []
    whole_times: list[float] = []
    worst = 0.0
    for _ in range(ticks):
        ref = grouped.filter(positions, np.zeros_like(positions), goals, gains)
        times.append(ref.solve_ms)
        if reference is not None:
            check = reference.filter(positions, np.zeros_like(positions), goals, gains)
            whole_times.append(check.solve_ms)
            worst = max(worst, float(np.abs(check.velocities - ref.velocities).max()))
        positions = positions + ref.velocities * grouped.dt
    ms = np.array(times)
    return {
        "arena_side_m": side,
        "ticks": ticks,
        "build_s": round(build_s, 2),
        "grouped_median_ms": float(np.median(ms)),
        "grouped_p90_ms": float(np.percentile(ms, 90)),
        "grouped_max_ms": float(ms.max()),
        "grouped_first_tick_ms": float(ms[0]),
        "ticks_with_a_group_qp": grouped.qp_solves,
        "group_qps": grouped.group_solves,
        "largest_group": grouped.largest_group,
        "whole_median_ms": float(np.median(whole_times)) if whole_times else None,
        "whole_p90_ms": float(np.percentile(whole_times, 90)) if whole_times else None,
        "max_velocity_difference_m_per_s": worst if whole_times else None,
    }


def time_neighbours(n: int, repeats: int) -> dict[str, float]:
    """Median time [ms] of the fast neighbours and of the reference diagram."""
    rng = np.random.default_rng(n)
    points = rng.uniform(0.001, 0.999, (n, 2))
    result: dict[str, float] = {}
    for name, run in [
        ("fast_ms", lambda: VoronoiDiagram(points).neighbours),
        ("reference_ms", lambda: bounded_voronoi(points)),
    ]:
        samples = []
        for _ in range(repeats):
            started = time.perf_counter()
            run()
            samples.append((time.perf_counter() - started) * 1e3)
        result[name] = float(np.median(samples))
    return result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--counts", type=int, nargs="+", default=[12, 50, 100, 300, 1000])
    parser.add_argument("--ticks", type=int, default=150, help="control ticks per run")
    parser.add_argument("--whole-max", type=int, default=100, help="largest n for the whole QP")
    parser.add_argument("--packed-max", type=int, default=1000, help="largest n started packed")
    parser.add_argument("--points", type=int, nargs="+", default=[100, 1000, 10000])
    parser.add_argument("--repeats", type=int, default=7, help="Voronoi timings per size")
    args = parser.parse_args()
    report: dict[str, object] = {
        "benchmark": "swarm_safety",
        "date": datetime.date.today().isoformat(),
        "machine": {
            "cpus": os.cpu_count(),
            "processor": platform.processor() or platform.machine(),
            "python": platform.python_version(),
            "load_average_1min_at_start": round(os.getloadavg()[0], 2),
        },
        "safety_spread": {
            str(n): time_safety(n, args.ticks, n <= args.whole_max, "spread") for n in args.counts
        },
        "safety_packed": {
            str(n): time_safety(n, args.ticks, n <= args.whole_max, "packed")
            for n in args.counts
            if n <= args.packed_max
        },
        "voronoi_neighbours": {str(n): time_neighbours(n, args.repeats) for n in args.points},
    }
    report["machine"]["load_average_1min_at_end"] = round(os.getloadavg()[0], 2)  # type: ignore[index]
    print(json.dumps(report, indent=2))


if __name__ == "__main__":
    main()
