"""What a run folder already holds, against a new run: nothing, the same run, or another.

A folder holds a run if it has a ``summary.json`` (the transaction's promise: then it holds
that run's other files too). That run is *the same run* as a new one if its ``scenario.toml``,
parsed, equals the new run's resolved scenario: every key counts (the seed, the duration, the
``--set`` overrides, whatever the scenario file says), the comments do not. The package's
version does not count: the same scenario run by another commit is the same run again.
Judge a folder under its lock (:mod:`~masnet_mj.output.claim`): a dead writer's commit is
finished when the lock is taken, and may leave another run there.
"""

from __future__ import annotations

import json
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from masnet_mj.scenario.config import Scenario
from masnet_mj.scenario.writer import scenario_toml

#: Keys named in a message about how two runs differ; more are counted.
SHOWN_KEYS = 3


@dataclass(frozen=True)
class EarlierRun:
    """The run a folder holds, against a new run.

    Attributes:
        status: Its ``summary.json``'s status (``complete``, ``interrupted``, ...), or None if
            unreadable.
        differs: The dotted keys of the resolved scenario whose values differ (``seed``,
            ``duration``, ``robots.count``); empty for the same run. ``scenario.toml`` itself
            when that file is missing or unreadable.
    """

    status: str | None
    differs: tuple[str, ...]

    @property
    def same(self) -> bool:
        return not self.differs

    def what_differs(self) -> str:
        """``seed differs``, ``seed, duration differ``, ``a, b, c and 2 more differ``."""
        shown = ", ".join(self.differs[:SHOWN_KEYS])
        more = len(self.differs) - SHOWN_KEYS
        verb = "differs" if len(self.differs) == 1 else "differ"
        return f"{shown}{f' and {more} more' if more > 0 else ''} {verb}"

    def describe(self) -> str:
        """``of the same scenario``, or ``of another scenario (seed, duration differ)``."""
        if self.same:
            return "of the same scenario"
        return f"of another scenario ({self.what_differs()})"


def _flat(table: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    """A parsed TOML document as dotted keys (arrays of tables, ``[[faults]]``, kept whole)."""
    flat: dict[str, Any] = {}
    for key, value in table.items():
        if isinstance(value, dict):
            flat.update(_flat(value, f"{prefix}{key}."))
        else:
            flat[f"{prefix}{key}"] = value
    return flat


def differing_keys(stored: dict[str, Any], scenario: Scenario) -> tuple[str, ...]:
    """The dotted keys where the parsed ``stored`` TOML and ``scenario`` differ, in the order
    of ``scenario``'s keys (keys only one of them has included)."""
    ours = _flat(tomllib.loads(scenario_toml(scenario)))
    theirs = _flat(stored)
    keys = list(ours) + [key for key in theirs if key not in ours]
    return tuple(key for key in keys if ours.get(key, None) != theirs.get(key, None))


def earlier_run(folder: Path, scenario: Scenario) -> EarlierRun | None:
    """The run ``folder`` holds, compared with a run of ``scenario``; None if it holds none."""
    summary_file = folder / "summary.json"
    if not summary_file.is_file():
        return None
    status = None
    try:
        summary = json.loads(summary_file.read_text(encoding="utf-8"))
        status = summary.get("status") if isinstance(summary, dict) else None
    except (OSError, ValueError):
        pass
    try:
        stored = tomllib.loads((folder / "scenario.toml").read_text(encoding="utf-8"))
    except (OSError, ValueError):  # a run of an older version, or a hand-edited folder
        return EarlierRun(status, ("scenario.toml",))
    return EarlierRun(status, differing_keys(stored, scenario))
