"""``masnet-mj reproduce``: the paper's study over seeds, and ``report.md`` with its figures."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from masnet_mj.exceptions import OutputError


def add_parser(sub: Any) -> None:
    """The ``reproduce`` subcommand and its options."""
    p = sub.add_parser("reproduce", help="run the paper's study over seeds and write report.md")
    p.add_argument(
        "--seeds",
        default="0-19",
        metavar="SPEC",
        help="seeds as for sweep: a range, a list or both, e.g. 0-19, 0,3,5, 0-4,10 (default 0-19)",
    )
    p.add_argument("--jobs", type=int, help="parallel runs (default: one per core)")
    p.add_argument(
        "--backend", choices=["local", "ray"], default="local", help="where runs execute"
    )
    p.add_argument("--ray-address", help="a Ray cluster to join (default: start one here)")
    p.add_argument("--duration", type=float, help="replace every scenario's duration [s]")
    p.add_argument("--out", type=Path, required=True, help="folder for runs/, report.md")


def main(args: argparse.Namespace) -> int:
    """Run the command; returns the exit status."""
    from masnet_mj.experiments.backends import default_jobs
    from masnet_mj.experiments.spec import parse_seeds

    seeds = parse_seeds(args.seeds)  # the sweep's grammar, and its one-line errors
    jobs = default_jobs() if args.jobs is None else args.jobs
    if jobs < 1:
        raise OutputError(f"--jobs: must be at least 1, got {jobs}")
    if args.duration is not None and not (0 < args.duration < float("inf")):
        raise OutputError(f"--duration: must be a positive number of seconds, got {args.duration}")
    from masnet_mj.output import probe_folder
    from masnet_mj.reproduce import paper_tasks, run_study, write_report

    probe_folder(args.out, "--out")
    tasks = paper_tasks(seeds, args.duration)
    print(f"reproduce: {len(tasks)} runs into {args.out / 'runs'}", flush=True)
    run_study(tasks, args.out, jobs, args.backend, args.ray_address, progress=True)
    claims = write_report(args.out, seeds, args.duration)
    for claim in claims:
        print(f"  {claim.key}: {claim.verdict}")
    print(f"wrote {args.out / 'report.md'}")
    return 0
