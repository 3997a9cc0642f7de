"""What the commands share: the scenario options, loading, exit statuses."""

from __future__ import annotations

import argparse
import os
import signal
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from masnet_mj import stopping
from masnet_mj.scenario import Scenario, load_scenario

EXIT_OK = 0
EXIT_BAD_INPUT = 2
EXIT_DIVERGED = 3
EXIT_INTERRUPTED = 130


def search_working_directory() -> None:
    """Let ``policy.algorithm = "module:Class"`` name a module in the current directory.

    ``python -m masnet_mj`` has that directory on ``sys.path`` already (first); the
    ``masnet-mj`` console script has its own ``bin/`` directory instead, so the command adds it
    here, last: a file there never shadows an installed package. ``python -P`` (or
    ``PYTHONSAFEPATH``) asks for no such directory, and gets none.
    """
    if sys.flags.safe_path:
        return
    try:
        here = os.getcwd()
    except OSError:  # the directory was removed under us: nothing to import from
        return
    if here not in sys.path and "" not in sys.path:
        sys.path.append(here)


def add_scenario_options(p: argparse.ArgumentParser) -> None:
    """``--seed``, ``--duration`` and ``--set``."""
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


def load(path: Path, args: argparse.Namespace, seed: int | None = None) -> Scenario:
    """The scenario at ``path`` with the command line's overrides."""
    return load_scenario(
        path,
        args.overrides,
        seed=args.seed if seed is None else seed,
        duration=args.duration,
    )


def given_overrides(args: argparse.Namespace) -> list[str]:
    """The overrides as they were typed, for the record."""
    given = [f"--set {item}" for item in args.overrides]
    if args.seed is not None:
        given.append(f"--seed {args.seed}")
    if args.duration is not None:
        given.append(f"--duration {args.duration}")
    return given


def exit_status(result: Any, held: Sequence[int] = ()) -> int:
    """The status of a command whose run ended as ``result`` (signals ``held`` while writing)."""
    if result.status == "diverged":
        return EXIT_DIVERGED
    if result.status == "interrupted":
        return stopping.exit_status(result.stop_signal or signal.SIGINT)
    if held:
        return stopping.exit_status(held[0])
    return EXIT_OK
