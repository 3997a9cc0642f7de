"""What the seed-by-seed studies (``consensus_settling.py``, ``equitable.py``) share.

Each runs ``scenarios/paper-static-consensus.toml`` once per setting and seed, one run at a time,
and prints one JSON object: the medians over seeds per setting, and the machine it ran on.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
import time
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
SCENARIO = ROOT / "scenarios" / "paper-static-consensus.toml"


def arguments(description: str) -> argparse.Namespace:
    """``--seeds N`` (seeds 0..N-1, default 10) and ``--duration S`` (default 40 s)."""
    parser = argparse.ArgumentParser(description=description)
    parser.add_argument("--seeds", type=int, default=10, help="seeds 0..N-1")
    parser.add_argument("--duration", type=float, default=40.0, help="[s] per run")
    return parser.parse_args()


def study(
    settings: Iterable[str],
    measure: Callable[[str, int], dict[str, float]],
    seeds: int,
) -> dict[str, dict[str, Any]]:
    """Per setting: the median over seeds of each figure, under ``worst_seed`` the largest, and
    under ``per_seed`` each seed's.

    Args:
        settings: Labels, each measured for seeds 0..seeds-1 in turn (progress on stderr).
        measure: One run's figures, from (label, seed).
        seeds: How many seeds.
    """
    results: dict[str, dict[str, Any]] = {}
    for label in settings:
        runs = []
        for seed in range(seeds):
            print(f"{label}: seed {seed}", file=sys.stderr)
            runs.append(measure(label, seed))
        figures: dict[str, Any] = {k: statistics.median(r[k] for r in runs) for k in runs[0]}
        figures["worst_seed"] = {k: max(r[k] for r in runs) for k in runs[0]}
        # Each seed's figures too: a ratio of medians hides the spread of per-seed ratios.
        figures["per_seed"] = runs
        results[label] = figures
    return results


def report(
    args: argparse.Namespace, key: str, results: dict[str, Any], load: tuple, started: float
) -> None:
    """Print the study's one JSON object: scenario, seeds, results under ``key``, machine."""
    document = {
        "scenario": SCENARIO.name,
        "seeds": list(range(args.seeds)),
        "duration_s": args.duration,
        "statistic": "median over seeds (worst_seed: largest over seeds)",
        key: results,
        "machine": {
            "platform": platform.platform(),
            "cpus": os.cpu_count(),
            "load_average_start": load,
            "load_average_end": os.getloadavg(),
            "wall_s": time.perf_counter() - started,
        },
    }
    print(json.dumps(document, indent=2))


def start() -> tuple[tuple[float, float, float], float]:
    """The load average and the clock at the start of a study."""
    return os.getloadavg(), time.perf_counter()
