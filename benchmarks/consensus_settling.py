"""How still the consensus ends, against how well it balances, for the settling keys.

    python benchmarks/consensus_settling.py              # seeds 0-9, 40 s, a few minutes
    python benchmarks/consensus_settling.py --seeds 3 --duration 10   # a quick look

Runs ``scenarios/paper-static-consensus.toml`` for each setting of ``policy.settle_tolerance``,
``policy.decision_period`` and ``policy.target_smoothing`` (the first is the paper's rule) and
each seed, one run at a time, and prints ONE JSON object on stdout (progress on stderr): per
setting, the median over seeds of

- ``h2_tail_mean``, ``h1_tail_mean``: the run summary's (the last 10 % of the rows);
- ``tail_speed``: the robots' mean speed |v| over the same rows [m/s];
- ``switches_per_robot_s``: changes of mode (CVT <-> encroach) per robot per second, whole run;
- ``tail_switches_per_robot_s``: the same over the tail only;

and each setting's ratios to the paper's rule (tail speed and H2 tail mean), the figures of
``docs/consensus.md``.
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

from masnet_mj.scenario import load_scenario  # noqa: E402
from masnet_mj.simulation import Simulation  # noqa: E402
from masnet_mj.tick import TickState  # noqa: E402

SCENARIO = ROOT / "scenarios" / "paper-static-consensus.toml"

#: (label, settle_tolerance, decision_period [s], target_smoothing [s]); the first is the
#: paper's rule.
SETTINGS = (
    ("paper", 0.0, 0.0, 0.0),
    ("tol 0.1", 0.1, 0.0, 0.0),
    ("period 0.5 s", 0.0, 0.5, 0.0),
    ("period 2 s", 0.0, 2.0, 0.0),
    ("smoothing 2 s", 0.0, 0.0, 2.0),
    ("tol 0.3, smoothing 1 s", 0.3, 0.0, 1.0),
)


class StillnessObserver:
    """Per tick: the robots' mean speed and how many changed mode since the last tick."""

    def __init__(self) -> None:
        self.speeds: list[float] = []
        self.switches: list[int] = []
        self._modes: np.ndarray | None = None

    def __call__(self, state: TickState) -> None:
        v = state.velocities
        self.speeds.append(float(np.mean(np.hypot(v[:, 0], v[:, 1]))))
        modes = state.targets.modes
        changed = 0 if self._modes is None else int(np.count_nonzero(modes != self._modes))
        self.switches.append(changed)
        self._modes = modes.copy()


def measure(
    seed: int, duration: float, setting: tuple[str, float, float, float]
) -> dict[str, float]:
    """One run's figures (see the module docstring)."""
    _, tolerance, period, smoothing = setting
    overrides = [
        f"policy.settle_tolerance={tolerance}",
        f"policy.decision_period={period}",
        f"policy.target_smoothing={smoothing}",
    ]
    scenario = load_scenario(SCENARIO, overrides, seed=seed, duration=duration)
    observer = StillnessObserver()
    result = Simulation(scenario).run([observer])
    summary = result.summary()
    rows = len(observer.speeds)
    tail = max(1, math.ceil(0.1 * rows))  # the summary's tail: the last tenth of the rows
    n, rate = scenario.robots.count, scenario.control.rate
    switches = np.array(observer.switches, dtype=float)
    return {
        "h2_tail_mean": summary["h2_tail_mean"],
        "h1_tail_mean": summary["h1_tail_mean"],
        "tail_speed": float(np.mean(observer.speeds[-tail:])),
        "switches_per_robot_s": float(switches.sum() / (n * max(rows - 1, 1) / rate)),
        "tail_switches_per_robot_s": float(switches[-tail:].sum() / (n * tail / rate)),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=10, help="seeds 0..N-1")
    parser.add_argument("--duration", type=float, default=40.0, help="[s] per run")
    args = parser.parse_args()
    load_start = os.getloadavg()
    started = time.perf_counter()
    settings: dict[str, Any] = {}
    for setting in SETTINGS:
        label, tolerance, period, smoothing = setting
        runs = []
        for seed in range(args.seeds):
            print(f"{label}: seed {seed}", file=sys.stderr)
            runs.append(measure(seed, args.duration, setting))
        medians = {key: statistics.median(r[key] for r in runs) for key in runs[0]}
        settings[label] = {
            "settle_tolerance": tolerance,
            "decision_period": period,
            "target_smoothing": smoothing,
            **medians,
        }
    paper = settings[SETTINGS[0][0]]
    for figures in settings.values():
        figures["tail_speed_over_paper"] = figures["tail_speed"] / paper["tail_speed"]
        figures["h2_tail_over_paper"] = figures["h2_tail_mean"] / paper["h2_tail_mean"]
    report = {
        "scenario": SCENARIO.name,
        "seeds": list(range(args.seeds)),
        "duration_s": args.duration,
        "statistic": "median over seeds",
        "settings": settings,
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
