"""The ``masnet-mj`` command line: one module per command.

Exit status: 0 on success; 2 on bad input (one line on stderr naming the file or ``--set``,
the key and the reason) or an output that cannot be written; 3 when the run diverged; 128 + the
signal when SIGINT (130), SIGHUP (129) or SIGTERM (143) stopped it (the files of what ran are
still written, marked as interrupted; so is a ``--rrd`` recording, which stays loadable).
"""

from __future__ import annotations

import argparse
import os
import signal
import sys
from collections.abc import Sequence
from typing import Any

from masnet_mj import stopping, versions
from masnet_mj.cli import compare, plot, reproduce, run, scenarios, sweep, video, view
from masnet_mj.cli.common import EXIT_BAD_INPUT, search_working_directory
from masnet_mj.exceptions import MasnetError

#: The subcommands, each a module with ``add_parser(subparsers)`` and ``main(args) -> int``.
COMMANDS = {
    "run": run,
    "compare": compare,
    "scenarios": scenarios,
    "sweep": sweep,
    "view": view,
    "video": video,
    "plot": plot,
    "reproduce": reproduce,
}


def parser() -> argparse.ArgumentParser:
    """The whole command line."""
    top = argparse.ArgumentParser(
        prog="masnet-mj",
        description="Multi-actuator-sensor network (CVT + workload consensus) in MuJoCo.",
    )
    top.add_argument(
        "--version",
        action=_PrintVersions,
        help="print masnet-mj's version and those of the libraries in use, then exit",
    )
    sub = top.add_subparsers(dest="command", required=True)
    for command in COMMANDS.values():
        command.add_parser(sub)
    return top


class _PrintVersions(argparse.Action):
    """``--version``: argparse's own version action would reflow the lines into one paragraph."""

    def __init__(self, option_strings: Sequence[str], dest: str, **kwargs: Any) -> None:
        super().__init__(option_strings, dest, nargs=0, default=argparse.SUPPRESS, **kwargs)

    def __call__(self, parser: argparse.ArgumentParser, *_: Any) -> None:
        print(versions.version_text())
        parser.exit()


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the console script; returns the exit status.

    The current directory joins the module search path (:func:`search_working_directory`),
    so that a scenario can name a policy in a module beside it.
    """
    args = parser().parse_args(argv)
    search_working_directory()
    try:
        with stopping.raising():
            return COMMANDS[args.command].main(args)
    except MasnetError as exc:
        print(f"masnet-mj: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except OSError as exc:
        from masnet_mj.output import DISK_ERRORS, write_error

        if exc.errno not in DISK_ERRORS:
            raise
        # A write no command expected to fail (the disk filled under it): still one line.
        print(f"masnet-mj: {write_error(exc, str(exc.filename or 'a file'))}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt as exc:
        # Outside the loop (loading, building the world): nothing ran. The loop itself stops
        # cleanly and returns a result marked as interrupted, and writing holds signals.
        print("masnet-mj: interrupted", file=sys.stderr)
        signum = exc.signum if isinstance(exc, stopping.Interrupted) else signal.SIGINT
        return stopping.exit_status(signum)


def console_main() -> None:
    """The console script: :func:`main`, then exit with its status.

    A stop signal that arrives once the command is done (a second Ctrl-C after the files are
    written) would otherwise kill the interpreter while it shuts down, and replace the status.
    """
    status = 0
    try:
        try:
            status = main()
        finally:
            for signum in stopping.STOP_SIGNALS:
                signal.signal(signum, signal.SIG_IGN)
    except BrokenPipeError:
        # stdout closed by a reader that stopped early (masnet-mj run ... | head): what the
        # command writes to files is written; what it prints has nowhere to go.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
    except KeyboardInterrupt as exc:
        # A signal after the command's own handlers were gone and before these were ignored:
        # what the command wrote is written; only the status says it was stopped.
        signum = exc.signum if isinstance(exc, stopping.Interrupted) else signal.SIGINT
        status = stopping.exit_status(signum)
    sys.exit(status)


__all__ = ["COMMANDS", "console_main", "main", "parser"]
