"""Scenes shared by the safety tests: a mink layer over robots placed by hand."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from masnet_mj import safety
from masnet_mj.scenario import ROBOT_RADIUS, Scenario, load_scenario, scenario_from_dict
from masnet_mj.simulation import Simulation, make_reference_filter
from masnet_mj.world import World

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"
# The paper's scenarios; the swarm ones are benchmarks (benchmarks/run.py), too big to run here.
SHIPPED = sorted(SCENARIOS.glob("paper-*.toml"))
HULL_DIAMETER = 2 * ROBOT_RADIUS
SEED = 0


def mink_scenario(positions: list[list[float]], **safety_keys: Any) -> Scenario:
    return scenario_from_dict(
        {
            "robots": {"count": len(positions), "positions": positions},
            "safety": {"mode": "mink", **safety_keys},
        }
    )


def mink_world(scenario: Scenario) -> World:
    """The scenario's robots, placed at its explicit positions, with no sources."""
    return World.build(
        np.array(scenario.robots.positions),
        np.zeros((0, 2)),
        timestep=scenario.control.timestep,
        force_limit=scenario.control.force_limit,
    )


def mink_filter(scenario: Scenario, world: World | None = None) -> safety.MinkSafety:
    world = mink_world(scenario) if world is None else world
    reference_filter = make_reference_filter(scenario, world)
    assert isinstance(reference_filter, safety.MinkSafety)
    return reference_filter


def tuned_layer(world: World, **options: Any) -> safety.MinkSafety:
    """A mink layer over ``world`` with the shipped tuning (50 Hz, 0.1 m/s, 5 mm, kp 8, kd 5)
    and these further keyword arguments of :meth:`MinkSafety.for_world`."""
    return safety.MinkSafety.for_world(
        world, control_period=0.02, max_speed=0.1, min_distance=0.005, kp=8.0, kd=5.0, **options
    )


def run_summary(name: str, *overrides: str, duration: float | None = None) -> dict[str, Any]:
    scenario = load_scenario(SCENARIOS / name, overrides, seed=SEED, duration=duration)
    return Simulation(scenario).run().summary()
