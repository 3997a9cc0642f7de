"""``masnet-mj compare``: several scenarios with one seed, H1 and H2 side by side."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from masnet_mj.cli.common import (
    EXIT_BAD_INPUT,
    EXIT_OK,
    add_scenario_options,
    exit_status,
    given_overrides,
    load,
)
from masnet_mj.exceptions import MasnetError
from masnet_mj.scenario import resolve_scenario


def add_parser(sub: Any) -> None:
    """The ``compare`` subcommand and its options."""
    compare = sub.add_parser("compare", help="run several scenarios with one seed, side by side")
    compare.add_argument(
        "scenarios", nargs="+", help="scenario TOML files, or shipped scenarios' names"
    )
    compare.add_argument("--out", type=Path, help="also write each run's files to OUT/<name>/")
    compare.add_argument(
        "--replace",
        action="store_true",
        help="replace earlier runs of other scenarios in OUT/<name>/ (default: keep them, and "
        "write to OUT/<name>-2/, ...)",
    )
    add_scenario_options(compare)


def main(args: argparse.Namespace) -> int:
    """Run the command; returns the exit status."""
    from masnet_mj.output import RunFolder, check_distinct, claim_folder, probe_folder, provenance

    # Validate every file before running any, so a typo in the last one costs no run time.
    paths = [resolve_scenario(given) for given in args.scenarios]
    first = load(paths[0], args)
    scenarios = [first] + [load(p, args, seed=first.seed) for p in paths[1:]]
    folders: list[RunFolder | None] = [None] * len(scenarios)
    kept: list[str] = []
    try:
        if args.out is not None:
            for path in paths:
                check_distinct(path, args.out)
            probe_folder(args.out, "--out")
            record = provenance(given_overrides(args))
            # Every lock before any run: a second writer is refused now. Two scenarios of one
            # name (or one file given twice) get folders of their own, and an earlier run of
            # another scenario in OUT/<name> is kept (this one goes to OUT/<name>-2, ...).
            for i, scenario in enumerate(scenarios):
                taken = [folder.path for folder in folders[:i] if folder is not None]
                claim = claim_folder(
                    args.out / scenario.name,
                    scenario,
                    record,
                    replace=args.replace,
                    taken=taken,
                )
                folders[i] = claim.folder
                line = claim.kept_line()
                if line is not None:
                    kept.append(line)
        rows, status, failure = _run_all(scenarios, folders)
    finally:
        for folder in folders:
            if folder is not None:
                folder.release()
    if rows:  # what ran is shown, also when a folder could not be written
        print(format_comparison(rows))
    for line in kept:
        print(line)
    if failure is not None:
        print(f"masnet-mj: {failure}", file=sys.stderr)
    return status


def _run_all(
    scenarios: list[Any], folders: list[Any]
) -> tuple[list[dict[str, Any]], int, str | None]:
    """Run each scenario into its folder (if any): the summaries, the status, and why a folder
    could not be written (a full disk, a folder removed under us), or None.

    A run whose folder cannot be written keeps its row (it ran; its folder keeps the previous
    run) and ends the comparison with exit status 2: the next folders are on the same disk.
    """
    from masnet_mj import stopping
    from masnet_mj.simulation import Simulation

    rows: list[dict[str, Any]] = []
    status = EXIT_OK
    for scenario, folder in zip(scenarios, folders, strict=True):
        sim = Simulation(scenario)
        try:
            if folder is not None:
                folder.begin(sim.info)
        except MasnetError as exc:
            return rows, EXIT_BAD_INPUT, str(exc)
        result = sim.run(
            observers=[folder] if folder else [],
            progress=True,
            spill=folder.spill if folder else None,
        )
        failure = None
        with stopping.deferred() as held:
            try:
                rows.append(folder.finish(result) if folder is not None else result.summary())
            except MasnetError as exc:
                rows.append(result.summary())
                failure = str(exc)
        status = exit_status(result, held)
        if failure is not None:
            return rows, EXIT_BAD_INPUT if status == EXIT_OK else status, failure
        if status != EXIT_OK:
            break
    return rows, status, None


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
            + ("" if r["status"] == "complete" else f"  ({r['status']})")
        )
    if len(rows) > 1 and rows[0]["h2_tail_mean"] > 0:
        for r in rows[1:]:
            ratio = r["h2_tail_mean"] / rows[0]["h2_tail_mean"]
            lines.append(f"H2 tail ratio {r['scenario']} / {rows[0]['scenario']}: {ratio:.3f}")
    return "\n".join(lines)
