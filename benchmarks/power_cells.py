"""The power-equitable baseline at swarm scale: power cells from the ridges against the KD-tree.

    python benchmarks/power_cells.py                  # 100 x 10^5, 300 x 3.10^5, 1000 x 10^6
    python benchmarks/power_cells.py --only 100 --repeats 5

Prints ONE JSON object on stdout (progress on stderr). For each shipped swarm scenario
(``scenarios/swarm-{100,300,1000}.toml``, its sensor grid), side by side in one process:

- ``assignment_ms``: one power assignment of the grid's sensors
  (:func:`~masnet_mj.partition.power.power_assignment`) for the robots spread uniformly over
  the arena and weights of a typical ascent's size (normal, 1 % of the arena's area), read off
  the power diagram's ridges (``raster``, the sensors' grid passed in) and by the lifted
  KD-tree (``kdtree``, no grid), median over ``--repeats``, the two alternating; and whether
  the two agree;
- ``policy_ms``: the policy stage of the full loop (``benchmarks/swarm_loop.py``'s
  ``one_tick``) with ``policy.algorithm = "power-equitable"``, median over ``--ticks`` ticks
  after one, with the grid and with it removed (the KD-tree), each in its own simulation.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))  # the checkout's package first, whatever is installed

from benchmarks.swarm_loop import one_tick  # noqa: E402
from masnet_mj.layout import sensor_positions  # noqa: E402
from masnet_mj.partition.power import power_assignment  # noqa: E402
from masnet_mj.partition.raster import SensorGrid  # noqa: E402
from masnet_mj.scenario import load_scenario  # noqa: E402
from masnet_mj.simulation import Simulation  # noqa: E402

SIZES = (100, 300, 1000)


def log(message: str) -> None:
    print(message, file=sys.stderr, flush=True)


def assignment_ms(robots: int, repeats: int) -> dict:
    """One power assignment by each path, side by side [ms]."""
    scenario = load_scenario(ROOT / "scenarios" / f"swarm-{robots}.toml")
    sensors = sensor_positions(scenario)
    grid = SensorGrid.of(sensors)
    assert grid is not None
    rng = np.random.default_rng(0)
    size = scenario.arena_size
    times: dict[str, list[float]] = {"raster": [], "kdtree": []}
    agree = True
    for _ in range(repeats):
        points = rng.uniform(0.0, size, (robots, 2))
        weights = rng.normal(0.0, 0.01 * size**2, robots)
        answers = {}
        for path, given in (("raster", grid), ("kdtree", None)):
            started = time.perf_counter()
            answers[path] = power_assignment(sensors, points, weights, given)[0]
            times[path].append((time.perf_counter() - started) * 1e3)
        agree &= bool(np.array_equal(answers["raster"], answers["kdtree"]))
    median = {path: statistics.median(t) for path, t in times.items()}
    return {
        "sensors": len(sensors),
        "median_ms": median,
        "ratio_kdtree_over_raster": median["kdtree"] / median["raster"],
        "agree": agree,
    }


def policy_ms(robots: int, ticks: int, grid: bool) -> float:
    """The power-equitable policy stage per tick of the full loop [ms], median."""
    path = ROOT / "scenarios" / f"swarm-{robots}.toml"
    scenario = load_scenario(path, ["policy.algorithm=power-equitable"])
    sim = Simulation(scenario)
    if not grid:
        sim.policy._grid = None  # type: ignore[attr-defined]
    episode = sim._start()
    one_tick(sim, episode, scenario)  # the first tick's ascent starts from zero weights
    return statistics.median(one_tick(sim, episode, scenario)["policy"] for _ in range(ticks))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", type=int, choices=SIZES, help="one swarm size")
    parser.add_argument("--repeats", type=int, default=5, help="assignments per path")
    parser.add_argument("--ticks", type=int, default=3, help="policy ticks timed per path")
    args = parser.parse_args()
    result: dict = {"load_average_start": list(os.getloadavg()), "swarms": {}}
    for robots in [args.only] if args.only else SIZES:
        log(f"swarm-{robots}: assignments")
        row = assignment_ms(robots, args.repeats)
        log(f"swarm-{robots}: policy ticks")
        with_grid = policy_ms(robots, args.ticks, grid=True)
        without = policy_ms(robots, args.ticks, grid=False)
        row["policy_ms"] = {"raster": with_grid, "kdtree": without, "ratio": without / with_grid}
        result["swarms"][f"swarm-{robots}"] = row
    result["load_average_end"] = list(os.getloadavg())
    print(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()
