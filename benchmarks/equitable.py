"""CVT, consensus and the power-equitable baseline side by side, over seeds.

    python benchmarks/equitable.py                    # seeds 0-9, 40 s, about 4 minutes
    python benchmarks/equitable.py --seeds 2 --duration 10

Runs ``scenarios/paper-static-consensus.toml`` with ``policy.algorithm`` set to ``cvt``,
``consensus`` and ``power-equitable`` (the same start, field and mink safety layer), one run at
a time, and prints ONE JSON object on stdout (progress on stderr): per policy, the median over
seeds of the run summary's ``h1_tail_mean`` and ``h2_tail_mean`` (the loop's, on the ordinary
Voronoi partition, the last 10 % of the rows) and their ratios to CVT's. For power-equitable it
adds ``power_h2_tail_mean``, H2 of the power cells the policy balances over the same rows, and
``power_worst_gap_final``, the largest |M_i - mean| / mean of those cells at the end.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import statistics
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))  # the checkout's package first, whatever is installed

from masnet_mj.metrics import workload_imbalance  # noqa: E402
from masnet_mj.policies import PowerEquitablePolicy  # noqa: E402
from masnet_mj.scenario import load_scenario  # noqa: E402
from masnet_mj.simulation import Simulation  # noqa: E402
from masnet_mj.tick import TickState  # noqa: E402

SCENARIO = ROOT / "scenarios" / "paper-static-consensus.toml"
POLICIES = ("cvt", "consensus", "power-equitable")


def measure(seed: int, duration: float, algorithm: str) -> dict[str, float]:
    """One run's figures (see the module docstring)."""
    scenario = load_scenario(
        SCENARIO, [f"policy.algorithm={algorithm}"], seed=seed, duration=duration
    )
    simulation = Simulation(scenario)
    policy = simulation.policy
    power_h2: list[float] = []
    gaps: list[float] = []

    def observe(state: TickState) -> None:
        if isinstance(policy, PowerEquitablePolicy) and policy.power_cells is not None:
            masses = policy.power_cells.masses
            power_h2.append(workload_imbalance(masses))
            gaps.append(float(np.max(np.abs(masses - masses.mean())) / masses.mean()))

    summary = simulation.run([observe]).summary()
    figures = {"h1_tail_mean": summary["h1_tail_mean"], "h2_tail_mean": summary["h2_tail_mean"]}
    if power_h2:
        tail = max(1, math.ceil(0.1 * len(power_h2)))  # the summary's tail
        figures["power_h2_tail_mean"] = float(np.mean(power_h2[-tail:]))
        figures["power_worst_gap_final"] = gaps[-1]
    return figures


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=10, help="seeds 0..N-1")
    parser.add_argument("--duration", type=float, default=40.0, help="[s] per run")
    args = parser.parse_args()
    load_start = os.getloadavg()
    started = time.perf_counter()
    policies: dict[str, Any] = {}
    for algorithm in POLICIES:
        runs = []
        for seed in range(args.seeds):
            print(f"{algorithm}: seed {seed}", file=sys.stderr)
            runs.append(measure(seed, args.duration, algorithm))
        policies[algorithm] = {key: statistics.median(r[key] for r in runs) for key in runs[0]}
        policies[algorithm]["worst_seed"] = {key: max(r[key] for r in runs) for key in runs[0]}
    cvt = policies["cvt"]
    for figures in policies.values():
        figures["h1_tail_over_cvt"] = figures["h1_tail_mean"] / cvt["h1_tail_mean"]
        figures["h2_tail_over_cvt"] = figures["h2_tail_mean"] / cvt["h2_tail_mean"]
    equitable = policies["power-equitable"]
    equitable["power_h2_tail_over_cvt"] = equitable["power_h2_tail_mean"] / cvt["h2_tail_mean"]
    report = {
        "scenario": SCENARIO.name,
        "seeds": list(range(args.seeds)),
        "duration_s": args.duration,
        "statistic": "median over seeds (worst_seed: largest over seeds)",
        "policies": policies,
        "machine": {
            "platform": platform.platform(),
            "cpus": os.cpu_count(),
            "load_average_start": load_start,
            "load_average_end": os.getloadavg(),
            "wall_s": time.perf_counter() - started,
        },
    }
    print(json.dumps(report, indent=2))


if __name__ == "__main__":
    main()
