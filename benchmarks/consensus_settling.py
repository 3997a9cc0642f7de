"""How still the consensus ends, against how well it balances, for the settling keys.

    python benchmarks/consensus_settling.py              # seeds 0-9, 40 s, a few minutes
    python benchmarks/consensus_settling.py --seeds 3 --duration 10   # a quick look

Runs ``scenarios/paper-static-consensus.toml`` for each setting of the settling keys
(``policy.settle_tolerance``, ``decision_period``, ``target_smoothing``, ``encroach``,
``hold_distance``; the first setting is the paper's rule, the last plain CVT) and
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

import json
import math
import sys
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))  # the checkout's package first

from benchmarks import seed_study
from masnet_mj.scenario import load_scenario
from masnet_mj.simulation import Simulation
from masnet_mj.tick import TickState

#: (label, the ``[policy]`` keys set); the first is the paper's rule.
SETTINGS: tuple[tuple[str, dict[str, Any]], ...] = (
    ("paper", {}),
    ("tol 0.1", {"settle_tolerance": 0.1}),
    ("period 0.5 s", {"decision_period": 0.5}),
    ("smoothing 2 s", {"target_smoothing": 2.0}),
    ("expected", {"encroach": "expected"}),
    ("expected, hold 2 mm", {"encroach": "expected", "hold_distance": 0.002}),
    ("expected, hold 5 mm", {"encroach": "expected", "hold_distance": 0.005}),
    ("cvt, for reference", {"algorithm": "cvt"}),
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


def measure(seed: int, duration: float, keys: dict[str, Any]) -> dict[str, float]:
    """One run's figures (see the module docstring)."""
    overrides = [f"policy.{key}={json.dumps(value)}" for key, value in keys.items()]
    scenario = load_scenario(seed_study.SCENARIO, overrides, seed=seed, duration=duration)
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
    args = seed_study.arguments(__doc__.splitlines()[0])
    load, started = seed_study.start()
    keys = dict(SETTINGS)
    settings = seed_study.study(
        keys, lambda label, seed: measure(seed, args.duration, keys[label]), args.seeds
    )
    paper = settings[SETTINGS[0][0]]
    for label, figures in settings.items():
        figures["policy"] = keys[label]
        figures["tail_speed_over_paper"] = figures["tail_speed"] / paper["tail_speed"]
        figures["h2_tail_over_paper"] = figures["h2_tail_mean"] / paper["h2_tail_mean"]
    seed_study.report(args, "settings", settings, load, started)


if __name__ == "__main__":
    main()
