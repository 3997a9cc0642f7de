"""CVT, consensus and the power-equitable baseline side by side, over seeds.

    python benchmarks/equitable.py                    # seeds 0-9, 40 s, a few minutes
    python benchmarks/equitable.py --seeds 2 --duration 10

Runs ``scenarios/paper-static-consensus.toml`` with ``policy.algorithm`` set to ``cvt``,
``consensus`` and ``power-equitable`` (the same start, field and mink safety layer), one run at
a time, and prints ONE JSON object on stdout (progress on stderr): per policy, the median over
seeds of the run summary's ``h1_tail_mean`` and ``h2_tail_mean`` (the last 10 % of the rows;
measured on the cells each robot serves: the nearest-robot cells for CVT and consensus, the
power cells for power-equitable) and their ratios to CVT's; ``h1_voronoi_tail_mean`` and
``h2_voronoi_tail_mean`` (the summary's), the same on the nearest-robot cells of the same
positions (the paper's eq. 2 and 5), and their ratios to CVT's; ``worst_gap_final``, the largest
|M_i - mean| / mean of the served cells at the end; and for CVT, ``power_cells_at_final_*``:
equal-workload power cells at CVT's own final positions (a long dual ascent), their H1, H2 and
H1 over CVT's final H1.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))  # the checkout's package first

from benchmarks import seed_study
from masnet_mj.metrics import information_uncertainty, workload_imbalance
from masnet_mj.partition.equitable import equalize_weights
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
    last: list[TickState] = []

    def keep_last(state: TickState) -> None:
        last[:] = [state]

    result = simulation.run([keep_last])
    summary = result.summary()
    masses = result.workloads[-1]
    figures = {
        key: summary[key]
        for key in (
            "h1_tail_mean",
            "h2_tail_mean",
            "h1_voronoi_tail_mean",
            "h2_voronoi_tail_mean",
        )
    }
    figures["worst_gap_final"] = float(np.max(np.abs(masses - masses.mean())) / masses.mean())
    if algorithm == "cvt":
        figures.update(_power_cells_at(simulation, last[-1]))
    return figures


def _power_cells_at(simulation: Simulation, state: TickState) -> dict[str, float]:
    """Equal-workload power cells at the final positions of a run, by a long dual ascent: H1
    and H2 on them, and H1 over the run's own final H1 on its Voronoi cells."""
    sensors, area = simulation.sensors, simulation.cell_area
    balance = equalize_weights(
        sensors,
        state.readings,
        state.positions,
        area,
        np.zeros(len(state.positions)),
        1.0,
        max_evaluations=2000,
        rtol=1e-6,
    )
    cells = balance.partition
    h1 = information_uncertainty(sensors, state.readings, state.positions, cells.assignment, area)
    return {
        "power_cells_at_final_h1": h1,
        "power_cells_at_final_h2": workload_imbalance(cells.masses),
        "power_cells_at_final_h1_over_voronoi": h1 / state.h1,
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
            # On equal terms: both on the paper's Voronoi cells.
            voronoi = key.replace("_tail", "_voronoi_tail")
            figures[voronoi.replace("_mean", "_over_cvt")] = figures[voronoi] / cvt[voronoi]
    for figures in policies.values():
        # Per seed, on equal terms (both on the Voronoi cells), beside the ratio of medians.
        figures["h2_voronoi_tail_over_cvt_per_seed"] = [
            run["h2_voronoi_tail_mean"] / base["h2_voronoi_tail_mean"]
            for run, base in zip(figures["per_seed"], cvt["per_seed"], strict=True)
        ]
    seed_study.report(args, "policies", policies, load, started)


if __name__ == "__main__":
    main()
