"""``masnet-mj compare``: several scenarios with one seed, H1 and H2 side by side."""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from masnet_mj.cli.common import EXIT_INTERRUPTED, add_scenario_options, load


def add_parser(sub: Any) -> None:
    """The ``compare`` subcommand and its options."""
    compare = sub.add_parser("compare", help="run several scenarios with one seed, side by side")
    compare.add_argument("scenarios", type=Path, nargs="+", help="scenario TOML files")
    compare.add_argument("--out", type=Path, help="also write each run's files to OUT/<name>/")
    add_scenario_options(compare)


def main(args: argparse.Namespace) -> int:
    """Run the command; returns the exit status."""
    from masnet_mj.output import check_writable, write_run
    from masnet_mj.simulation import Simulation

    # Validate every file before running any, so a typo in the last one costs no run time.
    first = load(args.scenarios[0], args)
    scenarios = [first] + [load(p, args, seed=first.seed) for p in args.scenarios[1:]]
    if args.out is not None:
        check_writable(args.out)
    rows = []
    for scenario in scenarios:
        result = Simulation(scenario).run(progress=True)
        summary = result.summary()
        if args.out is not None:
            write_run(result, args.out / scenario.name)
        rows.append(summary)
        if result.interrupted:
            break
    print(format_comparison(rows))
    return EXIT_INTERRUPTED if rows[-1]["interrupted"] else 0


def format_comparison(rows: Sequence[dict[str, Any]]) -> str:
    """A fixed-width table of H1 and H2 (final and tail mean), one row per run."""
    header = (
        f"{'scenario':<28} {'algorithm':<10} {'H1 final':>10} {'H1 tail':>10} "
        f"{'H2 final':>10} {'H2 tail':>10} {'dist':>8}"
    )
    lines = [f"seed {rows[0]['seed']}", header, "-" * len(header)]
    for r in rows:
        lines.append(
            f"{r['scenario']:<28} {r['algorithm']:<10} {r['h1_final']:>10.6f} "
            f"{r['h1_tail_mean']:>10.6f} {r['h2_final']:>10.3e} {r['h2_tail_mean']:>10.3e} "
            f"{r['mean_centroid_distance_final']:>8.5f}"
            + ("  (interrupted)" if r["interrupted"] else "")
        )
    if len(rows) > 1 and rows[0]["h2_tail_mean"] > 0:
        for r in rows[1:]:
            ratio = r["h2_tail_mean"] / rows[0]["h2_tail_mean"]
            lines.append(f"H2 tail ratio {r['scenario']} / {rows[0]['scenario']}: {ratio:.3f}")
    return "\n".join(lines)
