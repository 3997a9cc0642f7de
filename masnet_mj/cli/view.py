"""``masnet-mj view``: open a saved recording in the Rerun viewer."""

from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path
from typing import Any


def add_parser(sub: Any) -> None:
    """The ``view`` subcommand."""
    view = sub.add_parser("view", help="open a saved recording in the Rerun viewer")
    view.add_argument("rrd", type=Path, metavar="FILE", help="a .rrd recording")


def main(args: argparse.Namespace) -> int:
    """Open the viewer; returns its exit status."""
    from masnet_mj.exceptions import OutputError

    if not args.rrd.is_file():
        raise OutputError(f"{args.rrd}: no such recording")
    # The viewer that ships with rerun-sdk, as `python -m rerun`, so it is the one matching the
    # installed SDK whatever is on PATH.
    return subprocess.call([sys.executable, "-m", "rerun_cli", str(args.rrd)])
