"""Regenerate the reference summaries that ``tests/test_reference.py`` compares against.

Run only on purpose, when a change is meant to alter the results (and say so in the commit):

    python tests/data/regenerate_reference.py

Each file is the ``summary.json`` of one shipped scenario and seed, without the keys that
measure wall-clock time.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from masnet_mj.scenario import load_scenario
from masnet_mj.simulation import Simulation

ROOT = Path(__file__).resolve().parents[2]
REFERENCE = Path(__file__).resolve().parent / "reference"
SCENARIOS = ("paper-static-cvt", "paper-static-consensus", "paper-dynamic-consensus")
SEEDS = (0, 1, 2)
#: Keys that depend on the machine's speed or on where the file was read from.
UNSTABLE_KEYS = ("wall_time_s", "safety_solve_ms_mean", "scenario_file")


def reference_summary(name: str, seed: int) -> dict[str, object]:
    """The summary of one run, without the unstable keys."""
    scenario = load_scenario(ROOT / "scenarios" / f"{name}.toml", seed=seed)
    summary = Simulation(scenario).run().summary()
    return {k: v for k, v in summary.items() if k not in UNSTABLE_KEYS}


def main() -> int:
    REFERENCE.mkdir(exist_ok=True)
    for name in SCENARIOS:
        for seed in SEEDS:
            path = REFERENCE / f"{name}-seed{seed}.json"
            path.write_text(json.dumps(reference_summary(name, seed), indent=2) + "\n")
            print(f"wrote {path.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
