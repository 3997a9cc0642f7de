"""``masnet-mj scenarios``: the shipped scenarios, by name, with their descriptions."""

from __future__ import annotations

import argparse
from typing import Any

from masnet_mj.cli.common import EXIT_OK
from masnet_mj.scenario.shipped import description, shipped


def add_parser(sub: Any) -> None:
    """The ``scenarios`` subcommand."""
    sub.add_parser("scenarios", help="list the shipped scenarios (usable by name)")


def main(args: argparse.Namespace) -> int:
    """Print one line per shipped scenario."""
    names = shipped()
    width = max((len(name) for name in names), default=0)
    for name, path in names.items():
        print(f"{name:<{width}}  {description(path)}")
    return EXIT_OK
