"""CVT, consensus and the power-equitable baseline side by side, over seeds.

    python benchmarks/equitable.py                    # seeds 0-9, 40 s, a few minutes
    python benchmarks/equitable.py --seeds 2 --duration 10

Runs ``scenarios/paper-static-consensus.toml`` with ``policy.algorithm`` set to ``cvt``,
``consensus`` and ``power-equitable`` (the same start, field and mink safety layer), one run at
a time, and prints ONE JSON object on stdout (progress on stderr): per policy, the median over
seeds of the run summary's ``h1_tail_mean`` and ``h2_tail_mean`` (the last 10 % of the rows;
measured on the cells each robot serves: the nearest-robot cells for CVT and consensus, the
power cells for power-equitable) and their ratios to CVT's; ``voronoi_h1_tail_mean`` and
``voronoi_h2_tail_mean``, the same on the nearest-robot cells of the same positions; and
``worst_gap_final``, the largest |M_i - mean| / mean of the served cells at the end.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))  # the checkout's package first

from benchmarks import seed_study
from masnet_mj.metrics import information_uncertainty, workload_imbalance
from masnet_mj.partition import partition
from masnet_mj.scenario import load_scenario
from masnet_mj.simulation import Simulation
from masnet_mj.tick import TickState

POLICIES = ("cvt", "consensus", "power-equitable")


def measure(algorithm: str, seed: int, duration: float) -> dict[str, float]:
    """One run's figures (see the module docstring)."""
    scenario = load_scenario(
        seed_study.SCENARIO, [f"policy.algorithm={algorithm}"], seed=seed, duration=duration
    )
    simulation = Simulation(scenario)
    sensors, area = simulation.sensors, simulation.cell_area
    voronoi: list[tuple[float, float]] = []

    def observe(state: TickState) -> None:
        cells = partition(sensors, state.readings, state.positions, area)
        h1 = information_uncertainty(
            sensors, state.readings, state.positions, cells.assignment, area
        )
        voronoi.append((h1, workload_imbalance(cells.masses)))

    result = simulation.run([observe])
    summary = result.summary()
    tail = max(1, math.ceil(0.1 * len(voronoi)))  # the summary's tail
    masses = result.workloads[-1]
    return {
        "h1_tail_mean": summary["h1_tail_mean"],
        "h2_tail_mean": summary["h2_tail_mean"],
        "voronoi_h1_tail_mean": float(np.mean([h for h, _ in voronoi[-tail:]])),
        "voronoi_h2_tail_mean": float(np.mean([h for _, h in voronoi[-tail:]])),
        "worst_gap_final": float(np.max(np.abs(masses - masses.mean())) / masses.mean()),
    }


def main() -> None:
    args = seed_study.arguments(__doc__.splitlines()[0])
    load, started = seed_study.start()
    policies = seed_study.study(
        POLICIES, lambda label, seed: measure(label, seed, args.duration), args.seeds
    )
    cvt = policies["cvt"]
    for figures in policies.values():
        for key in ("h1_tail_mean", "h2_tail_mean"):
            figures[key.replace("_mean", "_over_cvt")] = figures[key] / cvt[key]
    seed_study.report(args, "policies", policies, load, started)


if __name__ == "__main__":
    main()
