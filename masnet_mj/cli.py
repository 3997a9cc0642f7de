"""The ``masnet-mj`` command line: run a scenario headless, or compare several.

Exit status: 0 on success, 2 on bad input (one line on stderr naming the file or ``--set``,
the key and the reason), 130 when interrupted with Ctrl-C (the files of what ran are still
written, marked as interrupted).
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from masnet_mj.exceptions import MasnetError
from masnet_mj.scenario import Scenario, load_scenario

EXIT_BAD_INPUT = 2
EXIT_INTERRUPTED = 130


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="masnet-mj",
        description="Multi-actuator-sensor network (CVT + workload consensus) in MuJoCo.",
    )
    sub = parser.add_subparsers(dest="command", required=True)

    def scenario_options(p: argparse.ArgumentParser) -> None:
        p.add_argument("--seed", type=int, help="replace the scenario's seed")
        p.add_argument("--duration", type=float, help="replace the scenario's duration [s]")
        p.add_argument(
            "--set",
            dest="overrides",
            action="append",
            default=[],
            metavar="SECTION.KEY=VALUE",
            help="override a scenario key (TOML value), e.g. --set policy.algorithm=consensus",
        )

    run = sub.add_parser("run", help="run one scenario headless")
    run.add_argument("scenario", type=Path, help="scenario TOML file")
    run.add_argument("--out", type=Path, help="output folder (default: out/<scenario name>)")
    scenario_options(run)

    compare = sub.add_parser("compare", help="run several scenarios with one seed, side by side")
    compare.add_argument("scenarios", type=Path, nargs="+", help="scenario TOML files")
    compare.add_argument("--out", type=Path, help="also write each run's files to OUT/<name>/")
    scenario_options(compare)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the console script; returns the exit status."""
    args = _parser().parse_args(argv)
    try:
        if args.command == "run":
            return _run(args)
        return _compare(args)
    except MasnetError as exc:
        print(f"masnet-mj: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT


def _load(path: Path, args: argparse.Namespace, seed: int | None = None) -> Scenario:
    return load_scenario(
        path,
        args.overrides,
        seed=args.seed if seed is None else seed,
        duration=args.duration,
    )


def _run(args: argparse.Namespace) -> int:
    from masnet_mj.output import check_writable, write_run
    from masnet_mj.simulation import Simulation

    scenario = _load(args.scenario, args)
    out_dir = args.out if args.out is not None else Path("out") / scenario.name
    check_writable(out_dir)
    result = Simulation(scenario).run(progress=True)
    summary = write_run(result, out_dir)
    _print_summary(summary, out_dir)
    return EXIT_INTERRUPTED if result.interrupted else 0


def _print_summary(summary: dict[str, Any], out_dir: Path) -> None:
    state = "INTERRUPTED at" if summary["interrupted"] else "ran"
    print(
        f"{summary['scenario']}: {state} {summary['sim_time_s']:.2f} s simulated in "
        f"{summary['wall_time_s']:.2f} s ({summary['algorithm']}, {summary['n_robots']} robots, "
        f"{summary['n_sensors']} sensors, seed {summary['seed']})"
    )
    print(
        f"  H1 final {summary['h1_final']:.6f}  tail mean {summary['h1_tail_mean']:.6f}\n"
        f"  H2 final {summary['h2_final']:.3e}  tail mean {summary['h2_tail_mean']:.3e}\n"
        f"  mean distance to centroid {summary['mean_centroid_distance_final']:.5f} m"
    )
    print(
        f"  robot-robot contacts {summary['robot_contacts']}, smallest centre distance "
        f"{summary['min_pair_distance']:.4f} m (safety: {summary['safety']}, "
        f"{summary['safety_failures']} failed solves)"
    )
    for warning in summary["mujoco_warnings"]:
        print(f"  MuJoCo warning: {warning}")
    print(f"  wrote {out_dir / 'summary.json'} and {out_dir / 'metrics.csv'}")


def _compare(args: argparse.Namespace) -> int:
    from masnet_mj.output import check_writable, write_run
    from masnet_mj.simulation import Simulation

    # Validate every file before running any, so a typo in the last one costs no run time.
    first = _load(args.scenarios[0], args)
    scenarios = [first] + [_load(p, args, seed=first.seed) for p in args.scenarios[1:]]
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


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
