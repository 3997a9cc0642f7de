"""Faults as scheduled events: robots that fail or join, sensors that drop out.

A :class:`FaultSchedule` holds the scenario's ``[[faults]]`` and the fleet's state: which robots
work and which sensors report. The loop asks it once per tick, before sensing, to apply the
events that are due (:meth:`FaultSchedule.apply`); the partition is then built on the working
robots only (:func:`partition_working`), so a failed robot's sensors report to the nearest
working robot, a failed robot has zero workload and H2 is taken over the working robots.
:class:`masnet_mj.recovery.RecoveryMeter` measures the recovery from each event. Plain numpy,
but for :func:`remove_from_collisions`, the one function that touches the MuJoCo model.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from masnet_mj import streams
from masnet_mj.partition import Partition
from masnet_mj.schedule import tick_of

if TYPE_CHECKING:
    from masnet_mj.partition import PartitionTracker
    from masnet_mj.scenario import Scenario
    from masnet_mj.scenario.fault_config import FaultConfig
    from masnet_mj.world import World


class FaultSchedule:
    """The scenario's faults and the fleet's state between them.

    Args:
        faults: The events, in any order.
        n_robots: Robots.
        n_sensors: Sensors.
        rng: The faults' own random stream (:data:`masnet_mj.streams.FAULTS`).
        rate: Control rate [Hz]: an event at ``time`` is due at tick
            :func:`~masnet_mj.schedule.tick_of` (time, rate), computed here once.
    """

    def __init__(
        self,
        faults: tuple[FaultConfig, ...],
        n_robots: int,
        n_sensors: int,
        rng: np.random.Generator,
        *,
        rate: float,
    ) -> None:
        # (tick, event), in the order they happen; events of one tick in the order given.
        self.pending = sorted(((tick_of(f.time, rate), f) for f in faults), key=lambda e: e[0])
        self.working = np.ones(n_robots, dtype=bool)
        # A robot that joins later waits, motors off, until it does.
        for fault in faults:
            if fault.kind == "robot_joins":
                self.working[fault.robot] = False
        self.reporting = np.ones(n_sensors, dtype=bool)
        self.removed: list[int] = []
        self.link_failure = 0.0
        self.rng = rng
        self.applied: list[FaultConfig] = []

    @classmethod
    def of(cls, scenario: Scenario, n_sensors: int) -> FaultSchedule | None:
        """The scenario's schedule, or None when it has no faults."""
        s = scenario
        if not s.faults:
            return None
        rng = streams.stream(s.seed, streams.FAULTS)
        return cls(s.faults, s.robots.count, n_sensors, rng, rate=s.control.rate)

    def apply(self, tick: int) -> list[FaultConfig]:
        """Apply the events due by control tick ``tick``; return them (empty when none was)."""
        due = []
        while self.pending and self.pending[0][0] <= tick:
            _, fault = self.pending.pop(0)
            self._apply(fault)
            due.append(fault)
        self.applied.extend(due)
        return due

    def _apply(self, fault: FaultConfig) -> None:
        if fault.kind == "robot_fails":
            self.working[fault.robot] = False
            if fault.remove:
                self.removed.append(int(fault.robot))  # type: ignore[arg-type]
        elif fault.kind == "robot_joins":
            self.working[fault.robot] = True
        elif fault.kind == "sensors_drop":
            alive = np.flatnonzero(self.reporting)
            n_drop = round(fault.fraction * len(alive))
            self.reporting[self.rng.choice(alive, size=n_drop, replace=False)] = False
        else:  # links_fail
            self.link_failure = fault.probability

    def links_up(self, n: int) -> np.ndarray:
        """This tick's working links: each fails with the current probability. Shape (n, n)."""
        up = self.rng.random((n, n)) >= self.link_failure
        up = np.triu(up, 1)
        return up | up.T | np.eye(n, dtype=bool)


def partition_working(
    tracker: PartitionTracker,
    positions: np.ndarray,
    working: np.ndarray,
    readings: np.ndarray | None,
) -> Partition:
    """The partition on the working robots only, mapped back to all robots.

    Args:
        tracker: A tracker built for the working robots (``working.sum()`` of them).
        positions: All robots. Shape (n, 2) [m].
        working: Shape (n,) bool.
        readings: This tick's readings, or None when the tracker's are static. Shape (m,).

    Returns:
        Assignment to robot indices among all n; a failed robot has workload 0 and its own
        position as centroid. With no robot working, the sensors report to the nearest robot
        of all and every workload is 0.
    """
    index = np.flatnonzero(working)
    if len(index) == 0:
        # Nobody works (all failed, or none joined yet): a valid state, and the run goes on.
        # The sensors report to the nearest robot of all, so H1 still measures the coverage
        # of where the robots stand; every workload is 0 and every target the robot itself.
        everyone = np.arange(len(positions))
        part = (
            tracker.update(positions) if readings is None else tracker.update(positions, readings)
        )
        return Partition(
            assignment=everyone[part.assignment],
            masses=np.zeros(len(positions)),
            centroids=positions.copy(),
        )
    if readings is None:
        part = tracker.update(positions[index])
    else:
        part = tracker.update(positions[index], readings)
    masses = np.zeros(len(positions))
    masses[index] = part.masses
    centroids = positions.copy()
    centroids[index] = part.centroids
    return Partition(assignment=index[part.assignment], masses=masses, centroids=centroids)


def remove_from_collisions(world: World, robot: int) -> None:
    """A removed robot collides with nothing from now on (its hull's contype and conaffinity 0)."""
    geom = world.hull_geom_ids[robot]
    world.model.geom_contype[geom] = 0
    world.model.geom_conaffinity[geom] = 0
