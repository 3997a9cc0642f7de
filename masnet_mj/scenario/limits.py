"""Bounds that keep a run finite and startable, checked when the scenario is built.

A scenario can be valid key by key and still never finish (``duration = 1e308``), hang in its
first tick (``control.rate = 1e-300`` makes one tick of 10^300 physics steps), or ask for more
memory than the machine has (``sensors.grid = [100000, 100000]``). Each bound below fails with
one line before anything is built.
"""

from __future__ import annotations

import math
import os
from typing import TYPE_CHECKING, NoReturn

from masnet_mj.exceptions import ScenarioError

if TYPE_CHECKING:
    from masnet_mj.scenario.config import Scenario

#: Control ticks in one run (10^8 ticks is 23 days of simulated time at 50 Hz).
MAX_TICKS = 10**8
#: Physics steps in one control tick.
MAX_SUBSTEPS = 10**4
#: Physics steps in one run.
MAX_PHYSICS_STEPS = 10**10
#: Side of the largest arena [m]: far beyond any swarm, well below overflow of size^2.
MAX_ARENA_SIZE = 1e4
#: Robots in one scene (MuJoCo's arrays and the safety layer grow with them).
MAX_ROBOTS = 10**5
#: Bytes the loop keeps per sensor: position, reading, assignment, the tracker's margin,
#: keys and moments, and scratch (measured about 150 at 10^6 sensors; rounded up).
BYTES_PER_SENSOR = 256
#: Share of the machine's memory the sensors may take.
MEMORY_SHARE = 0.5


def machine_memory() -> int | None:
    """Physical memory [bytes], or None where the platform does not say."""
    try:
        return os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return None


def check_limits(s: Scenario) -> None:
    """Fail with one line if the run could not finish or start on this machine."""
    ticks = s.duration * s.control.rate
    if not ticks <= MAX_TICKS:  # also catches an infinite product of two huge values
        _fail(
            "duration",
            f"{s.duration:g} s at {s.control.rate:g} Hz is {ticks:.3g} control "
            f"ticks; at most {MAX_TICKS:.0e}",
            ("control.rate",),
        )
    substeps = (
        1.0 / (s.control.rate * s.control.timestep)
        if s.control.rate * s.control.timestep > 0
        else math.inf
    )
    if not substeps <= MAX_SUBSTEPS:
        _fail(
            "control.rate",
            f"one control tick would be {substeps:.3g} physics steps of "
            f"{s.control.timestep:g} s; at most {MAX_SUBSTEPS}",
            ("control.timestep",),
        )
    if ticks * substeps > MAX_PHYSICS_STEPS:
        _fail(
            "duration",
            f"the run would take {ticks * substeps:.3g} physics steps; at most "
            f"{MAX_PHYSICS_STEPS:.0e}",
            ("control.rate", "control.timestep"),
        )
    if s.arena_size > MAX_ARENA_SIZE:
        _fail("arena.size", f"{s.arena_size:g} m; at most {MAX_ARENA_SIZE:g} m")
    if s.robots.count > MAX_ROBOTS:
        _fail("robots.count", f"{s.robots.count} robots; at most {MAX_ROBOTS}")
    memory = machine_memory()
    needed = s.sensors.n_sensors * BYTES_PER_SENSOR
    if memory is not None and needed > MEMORY_SHARE * memory:
        key = "sensors.grid" if s.sensors.layout == "grid" else "sensors.count"
        _fail(
            key,
            f"{s.sensors.n_sensors:.3g} sensors need about {needed / 2**30:.3g} GiB; "
            f"this machine has {memory / 2**30:.3g} GiB",
        )


def _fail(key: str, reason: str, related: tuple[str, ...] = ()) -> NoReturn:
    raise ScenarioError("Scenario", key, reason, related)
