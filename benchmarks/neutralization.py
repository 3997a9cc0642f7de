"""Does consensus clean sooner than CVT? The neutralize-* scenarios over seeds.

    python benchmarks/neutralization.py                 # seeds 0-4, both scenarios, ~5 min
    python benchmarks/neutralization.py --seeds 2 --scenarios neutralize-corner

Runs each ``scenarios/<name>.toml`` with ``policy.algorithm`` = cvt and consensus for each seed
(the seed draws the robots' start), one run at a time, and prints ONE JSON object on stdout
(progress on stderr): per scenario and algorithm, each seed's ``time_to_clean`` [s] (None: not
clean by the end), ``gas_final`` [density m^2], ``idle_time_mean`` [s] and
``idle_fraction_mean`` (idle until clean, and as a fraction of the job: ``docs/metrics.md``) and
``neutralizer_used_cv``, their medians, and the seeds on which consensus cleaned sooner.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))  # the checkout's package first, whatever is installed

from masnet_mj.scenario import load_scenario  # noqa: E402
from masnet_mj.simulation import Simulation  # noqa: E402

ALGORITHMS = ("cvt", "consensus")
FIGURES = (
    "time_to_clean",
    "gas_final",
    "idle_time_mean",
    "idle_fraction_mean",
    "neutralizer_used_cv",
)


def _median(values: list[Any]) -> float | None:
    # A run that never cleans counts as slower than any that did (median over finite + inf).
    finite = [float("inf") if v is None else v for v in values]
    m = statistics.median(finite)
    return None if m == float("inf") else m


def run(name: str, seeds: int) -> dict[str, Any]:
    """Figures of one scenario: per algorithm, per seed and their medians."""
    out: dict[str, Any] = {}
    for algorithm in ALGORITHMS:
        rows = []
        for seed in range(seeds):
            scenario = load_scenario(
                ROOT / "scenarios" / f"{name}.toml", [f"policy.algorithm={algorithm}"], seed=seed
            )
            summary = Simulation(scenario).run().summary()
            rows.append({k: summary[k] for k in FIGURES})
            print(f"{name} {algorithm} seed {seed}: {rows[-1]}", file=sys.stderr)
        out[algorithm] = {
            "per_seed": rows,
            "median": {k: _median([r[k] for r in rows]) for k in FIGURES},
        }

    def clean(row: dict[str, Any]) -> float:
        return float("inf") if row["time_to_clean"] is None else row["time_to_clean"]

    pairs = zip(out["consensus"]["per_seed"], out["cvt"]["per_seed"], strict=True)
    out["consensus_cleans_sooner_on_seeds"] = [
        seed for seed, (c, v) in enumerate(pairs) if clean(c) < clean(v)
    ]
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument(
        "--scenarios", nargs="+", default=["neutralize-corner", "neutralize-plumes"]
    )
    args = parser.parse_args()
    result = {"seeds": args.seeds, "scenarios": {n: run(n, args.seeds) for n in args.scenarios}}
    print(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()
