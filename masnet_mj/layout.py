"""Where a scenario's robots start and its sensors stand: the one place that draws them.

The simulation, and any policy that needs the sensors' positions, call these; each draw comes
from its own random stream (:mod:`masnet_mj.streams`), so the same scenario and seed always give
the same layout.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from masnet_mj import placement, streams

if TYPE_CHECKING:
    from masnet_mj.scenario import Scenario


def start_positions(scenario: Scenario) -> np.ndarray:
    """The robots' start: ``robots.positions``, or random in the start box. Shape (n, 2) [m]."""
    s = scenario
    if s.robots.positions is not None:
        return np.array(s.robots.positions, dtype=float)
    lo, hi = s.start_region
    rng = streams.stream(s.seed, streams.ROBOTS)
    return placement.random_start(s.robots.count, lo, hi, s.robots.min_separation, rng)


def sensor_positions(scenario: Scenario) -> np.ndarray:
    """The static sensors q_j: a grid of cell centres, or uniform random. Shape (m, 2) [m]."""
    s = scenario
    if s.sensors.layout == "grid":
        return placement.grid_sensors(*s.sensors.grid, size=s.arena_size)
    rng = streams.stream(s.resolved_seed(s.sensors.layout_seed), streams.SENSORS)
    return placement.random_sensors(s.sensors.count, rng, size=s.arena_size)
