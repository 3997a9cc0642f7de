"""The ``[[faults]]`` tables: scheduled events that break the network during a run."""

from __future__ import annotations

import typing
from dataclasses import dataclass, field
from typing import Any, ClassVar, Literal

from masnet_mj.exceptions import ScenarioError
from masnet_mj.scenario.values import check_fields, describe, meta, public_fields

FaultKind = Literal["robot_fails", "robot_joins", "sensors_drop", "links_fail"]
FAULT_KINDS: tuple[str, ...] = typing.get_args(FaultKind)
#: The kinds that name a robot.
ROBOT_KINDS = ("robot_fails", "robot_joins")


@dataclass(frozen=True)
class FaultConfig:
    """One scheduled fault (``docs/mission.md``).

    ``robot_fails``: robot ``robot`` stops at ``time`` (motors off), an obstacle, or with
    ``remove = true`` without collisions. ``robot_joins``: robot ``robot`` waits, motors off, until
    ``time``. ``sensors_drop``: a random ``fraction`` of the working sensors reads 0 from ``time``
    on. ``links_fail``: from ``time`` on, each link of the policy fails with ``probability`` per
    tick. The recovery (``docs/metrics.md``): the measure's level, a trailing mean over
    ``recovery_window`` seconds, counts as recovered from the tick from which it stays within
    ``recovery_factor`` times its mean over the ``recovery_window`` seconds before the event to
    the end, with at least ``recovery_hold`` seconds of run left to show it.
    """

    SECTION: ClassVar[str] = "faults"

    kind: FaultKind = "robot_fails"
    time: float = field(default=0.0, metadata=meta(nonneg=True, doc="[s]"))
    robot: int | None = field(default=None, metadata=meta(nonneg=True))
    remove: bool = field(default=False, metadata=meta(doc="true: no collisions once failed"))
    fraction: float = field(default=0.0, metadata=meta(nonneg=True, unit=True))
    probability: float = field(default=0.0, metadata=meta(nonneg=True, unit=True))
    recovery_factor: float = field(
        default=2.0, metadata=meta(positive=True, doc="band: this many times the baseline")
    )
    recovery_window: float = field(
        default=2.0, metadata=meta(positive=True, doc="[s] of the baseline and of the level")
    )
    recovery_hold: float = field(
        default=2.0, metadata=meta(nonneg=True, doc="[s] in the band, at least, to the end")
    )

    def __post_init__(self) -> None:
        check_fields(self, self.SECTION)
        if self.kind in ROBOT_KINDS and self.robot is None:
            raise ScenarioError(
                type(self).__name__, "faults.robot", f"is required with kind = {self.kind!r}"
            )


def faults_from(value: Any, source: str) -> tuple[FaultConfig, ...]:
    """``faults = [...]`` (a TOML array of tables, or FaultConfig objects) as FaultConfigs.

    Raises:
        ScenarioError: ``faults[i].key: reason``.
    """
    if not isinstance(value, list | tuple):
        raise ScenarioError(source, "faults", f"must be a list of tables, got {describe(value)}")
    out = []
    names = [f.name for f in public_fields(FaultConfig)]
    for i, item in enumerate(value):
        if isinstance(item, FaultConfig):
            out.append(item)
            continue
        if not isinstance(item, dict):
            raise ScenarioError(source, f"faults[{i}]", f"must be a table, got {describe(item)}")
        for key in item:
            if key not in names:
                raise ScenarioError(
                    source, f"faults[{i}].{key}", f"unknown key. Available keys: {', '.join(names)}"
                )
        try:
            out.append(FaultConfig(**item))
        except ScenarioError as exc:
            key = exc.key.replace("faults.", f"faults[{i}].", 1)
            raise ScenarioError(source, key, exc.reason) from None
    return tuple(out)
