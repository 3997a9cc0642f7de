"""Time per safety solve: one mink IK step for 12 robots and for 50 (figures: docs/safety.md).

Runs ``paper-static-consensus`` with ``safety.mode = "mink"`` and records the wall time of the
safety filter at every control tick, from the packed start (every pair in range) to the spread
configuration; once as shipped (the closed form where no collision row binds, mink's QP
elsewhere: ``fast``) and once with every tick through the QP (``qp``), alternately, so that
both see the same load. ``fast_path_fraction`` is the share of ticks the closed form took.
Prints one JSON document to stdout::

    python benchmarks/safety_solve.py [--duration 20] [--counts 12 50] [--repeats 1]

Run it from a checkout (``python benchmarks/safety_solve.py``): it reads the scenario from
``scenarios/`` next to this folder.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))  # the checkout's package, even when another copy is installed

from masnet_mj.safety import MinkSafety  # noqa: E402
from masnet_mj.scenario import load_scenario  # noqa: E402
from masnet_mj.simulation import Simulation  # noqa: E402
from masnet_mj.tick import TickState  # noqa: E402

SCENARIO = ROOT / "scenarios" / "paper-static-consensus.toml"

# 50 robots 0.05 m apart do not fit in the paper's (0, 0.2)^2 start box; they start packed in
# (0, 0.5)^2 instead, the same density of pairs in range at the start.
START_BOX = {12: "[[0.0, 0.0], [0.2, 0.2]]", 50: "[[0.0, 0.0], [0.5, 0.5]]"}


def time_solves(n_robots: int, duration: float, fast_path: bool) -> dict[str, float | int]:
    """Run the scenario with n_robots and summarise the per-tick safety solve times [ms]."""
    box = START_BOX.get(n_robots, "[[0.0, 0.0], [1.0, 1.0]]")
    scenario = load_scenario(
        SCENARIO,
        [
            "safety.mode=mink",
            f"robots.count={n_robots}",
            f"robots.start_box={box}",
        ],
        duration=duration,
    )
    times: list[float] = []

    def record(state: TickState) -> None:
        if not state.final:  # the final measurement's decision is not acted on
            times.append(state.reference.solve_ms)

    sim = Simulation(scenario)
    layer = sim.safety
    assert isinstance(layer, MinkSafety)
    layer.solver = "auto" if fast_path else "qp"  # the shipped choice, or the QP every tick
    result = sim.run(observers=[record])
    ms = np.array(times)
    return {
        "ticks": len(ms),
        "fast_path_fraction": layer.fast_solves / max(1, len(ms)),
        "median_ms": float(np.median(ms)),
        "p90_ms": float(np.percentile(ms, 90)),
        "mean_ms": float(ms.mean()),
        "failures": int(result.extra["safety_failures"]),
        "robot_contacts": int(result.extra["robot_contacts"]),
    }


def compare(n_robots: int, duration: float, repeats: int) -> dict[str, dict[str, float | int]]:
    """The shipped layer and the QP on every tick, run alternately; medians over repeats."""
    runs: dict[str, list[dict[str, float | int]]] = {"fast": [], "qp": []}
    for _ in range(repeats):
        runs["fast"].append(time_solves(n_robots, duration, fast_path=True))
        runs["qp"].append(time_solves(n_robots, duration, fast_path=False))
    return {
        mode: {key: float(np.median([r[key] for r in results])) for key in results[0]}
        for mode, results in runs.items()
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=20.0, help="simulated seconds per run")
    parser.add_argument("--counts", type=int, nargs="+", default=[12, 50], help="robot counts")
    parser.add_argument("--repeats", type=int, default=1, help="runs of each mode (medians)")
    args = parser.parse_args()
    load = os.getloadavg()
    report = {
        "benchmark": "safety_solve",
        "scenario": SCENARIO.name,
        "duration_s": args.duration,
        "machine": {
            "cpus": os.cpu_count(),
            "processor": platform.processor() or platform.machine(),
            "python": platform.python_version(),
            "load_average_1min_at_start": round(load[0], 2),
            "openblas_num_threads": os.environ.get("OPENBLAS_NUM_THREADS", "unset"),
        },
        "robots": {str(n): compare(n, args.duration, args.repeats) for n in args.counts},
    }
    report["machine"]["load_average_1min_at_end"] = round(os.getloadavg()[0], 2)
    print(json.dumps(report, indent=2))


if __name__ == "__main__":
    main()
