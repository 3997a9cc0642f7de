"""``masnet-mj sweep``: scenarios × grid points × seeds, each run in its own folder, in parallel.

Exit status: 0 if every run completed; 2 on bad input for the whole sweep (a scenario that
does not load, a bad ``--seeds`` or ``--grid``, Ray missing for ``--backend ray``); 3 if some
runs diverged or failed (each recorded in ``runs.csv`` with its reason); 128 + the signal if
the sweep was stopped (the runs that finished keep their folders: run it again to resume).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any


def add_parser(sub: Any) -> None:
    """The ``sweep`` subcommand and its options."""
    p = sub.add_parser(
        "sweep",
        help="run scenarios over seeds and a parameter grid, in parallel",
        description="Every (scenario × grid point × seed) run in DIR/runs/<run_id>/; "
        "runs.csv, aggregate.csv (and paired.csv with --baseline) in DIR. Resumable.",
    )
    p.add_argument("scenarios", nargs="+", metavar="SCENARIO", help="TOML files or shipped names")
    p.add_argument("--seeds", required=True, metavar="SPEC", help="e.g. 0-19 or 0,3,5")
    p.add_argument(
        "--grid",
        action="append",
        default=[],
        metavar="KEY=V1,V2,...",
        help="sweep a scenario key over values (TOML values); repeat for a product grid",
    )
    p.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="SECTION.KEY=VALUE",
        help="override a key in every run",
    )
    p.add_argument("--duration", type=float, help="replace every scenario's duration [s]")
    p.add_argument("--out", type=Path, required=True, metavar="DIR", help="the sweep's folder")
    p.add_argument("--jobs", type=int, help="parallel runs (default: one per core)")
    p.add_argument("--backend", default="local", help="local (worker processes) or ray")
    p.add_argument(
        "--ray-address", metavar="ADDR", help="a Ray cluster (auto, HOST:PORT); default: local"
    )
    p.add_argument(
        "--replace",
        action="store_true",
        help="replace earlier runs of other settings (another --duration, --set) that DIR "
        "holds under this sweep's run ids (default: refuse)",
    )
    p.add_argument(
        "--baseline",
        metavar="SCENARIO",
        help="also run this scenario and write per-seed ratios to it (paired.csv)",
    )


def main(args: argparse.Namespace) -> int:
    """Run the command; returns the exit status."""
    from masnet_mj.experiments import build_spec, run_sweep

    spec = build_spec(
        args.scenarios,
        args.seeds,
        grid=args.grid,
        overrides=args.overrides,
        duration=args.duration,
        baseline=args.baseline,
    )
    outcome = run_sweep(
        spec,
        args.out,
        jobs=args.jobs,
        backend=args.backend,
        ray_address=args.ray_address,
        progress=True,
        replace=args.replace,
    )
    counts: dict[str, int] = {}
    for row in outcome.rows:
        counts[row["status"]] = counts.get(row["status"], 0) + 1
    tally = ", ".join(f"{n} {status}" for status, n in counts.items())
    reuse = f"{outcome.reused} reused (complete already)" if outcome.reused else ""
    if outcome.replaced:
        reuse += ", " if reuse else ""
        reuse += f"{len(outcome.replaced)} replaced earlier runs of other settings"
    reuse = f"; {reuse}" if reuse else ""
    print(f"sweep: {len(outcome.rows)} runs ({tally}){reuse}; wrote {args.out / 'runs.csv'}")
    for row in outcome.rows:
        if row["status"] in ("failed", "diverged"):
            print(f"masnet-mj: {row['run_id']}: {row['status']}: {row['reason']}", file=sys.stderr)
    return outcome.exit_status
