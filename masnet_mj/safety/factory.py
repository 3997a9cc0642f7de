"""The scenario's safety layer, built on the scenario's world."""

from __future__ import annotations

from typing import TYPE_CHECKING

from masnet_mj.safety.base import PassThrough, ReferenceFilter
from masnet_mj.safety.mink_layer import MinkSafety

if TYPE_CHECKING:
    from masnet_mj.scenario import Scenario
    from masnet_mj.world import World


def make_reference_filter(scenario: Scenario, world: World) -> ReferenceFilter:
    """The scenario's safety layer (``safety.mode``)."""
    if scenario.safety.mode == "none":
        return PassThrough()
    if scenario.safety.mode == "mink":
        return MinkSafety.for_world(
            world,
            control_period=1.0 / scenario.control.rate,
            max_speed=scenario.safety.max_speed,
            min_distance=scenario.safety.min_distance,
            kp=scenario.control.kp,
            kd=scenario.control.kd,
            # solver="auto": the layer's solver.choose() decides, by scene size.
            coupling=scenario.safety.coupling,
        )
    raise ValueError(f"unknown safety mode {scenario.safety.mode!r}")  # pragma: no cover
