"""Sensors to robots: each period's readings reach their robot, are lost, or reach nobody.

Every control period each sensor sends its reading to the robot whose cell it is in (the
sensors find their nearest actuator themselves, from the true positions: paper section 2.2).
A sensor with no robot within ``network.sensor_range`` reports to nobody; a sent reading is
lost with probability ``network.loss``, independently of every other; the rest arrive
``network.delay`` later. A robot never sees single readings: what arrives is its cell's sums,
the mass and first moment of the readings that got through (eq. 4 and 7 over them), so the
channel keeps O(n) numbers per period in flight, whatever the number of sensors.

The lost readings are drawn by geometric skips (the gaps between successes of a Bernoulli
process): O(m p) draws a period rather than m. The sums of the readings that got through are
the cell's true sums minus the sums over the missing ones, or summed directly when most are
missing, whichever touches fewer sensors. Plain numpy.
"""

from __future__ import annotations

from collections import deque
from typing import NamedTuple

import numpy as np

from masnet_mj.partition import Partition

# Below this fraction of the cell's true mass, a subtracted mass is rounding, not gas: the
# missing readings held all of it (with subtraction, m - m leaves a few ulps, not 0).
_CANCELLED = 1e-9


class _Packet(NamedTuple):
    """One period's sums per robot, in flight."""

    sent: int  # tick
    mass: np.ndarray  # (n,) sum of the readings that got through
    moment: np.ndarray  # (n, 2) sum of reading * q over them [m]
    arrived: np.ndarray  # (n,) int, readings that got through


class CellBeliefs(NamedTuple):
    """What each robot believes of its own cell this tick.

    Attributes:
        masses: Sum of the readings received (not yet times Delta A). Shape (n,).
        centroids: Their weighted centroid; the robot's own measured position where it holds
            no mass (eq. 7's 0/0, as for a massless cell without a network). Shape (n, 2) [m].
        stamps: Tick whose readings these are; -1 where none ever arrived. Shape (n,) int.
    """

    masses: np.ndarray
    centroids: np.ndarray
    stamps: np.ndarray


class ReadingChannel:
    """The sensors' readings on their way to the robots.

    Args:
        sensors: Sensor positions q_j. Shape (m, 2) [m].
        cell_area: Delta A, the area each sensor stands for [m^2].
        n_robots: n.
        loss: Probability a sent reading is lost, in [0, 1].
        sensor_range: Farthest a sensor reaches [m]; None: any distance.
        delay_ticks: Control periods between sending and arrival (>= 0).
        rng: The losses' own stream.
    """

    def __init__(
        self,
        sensors: np.ndarray,
        cell_area: float,
        n_robots: int,
        *,
        loss: float,
        sensor_range: float | None,
        delay_ticks: int,
        rng: np.random.Generator,
    ) -> None:
        self.sensors = np.asarray(sensors, dtype=float)
        # x and y apart, contiguous: gathering a subset of an (m, 2) array's rows by fancy
        # indexing is ten times slower than gathering two plain arrays.
        self._x = np.ascontiguousarray(self.sensors[:, 0])
        self._y = np.ascontiguousarray(self.sensors[:, 1])
        self.cell_area, self.n = cell_area, n_robots
        self.loss, self.sensor_range, self.delay = loss, sensor_range, delay_ticks
        self.rng = rng
        self._in_flight: deque[_Packet] = deque()
        self.mass = np.zeros(self.n)
        # NaN: no centroid believed (nothing received yet, or only zero readings).
        self.centroid = np.full((self.n, 2), np.nan)
        self.stamps = np.full(self.n, -1, dtype=np.int64)
        #: Counts over the run: readings sent (a sensor in range of a robot), lost, and not
        #: sent (no robot in range).
        self.sent = self.lost = self.unreported = 0

    def lost_sensors(self, m: int) -> np.ndarray:
        """Indices of the sensors whose reading is lost this period, each with probability
        ``loss``, sorted. Shape (k,) int."""
        p = self.loss
        if p <= 0.0:
            return np.zeros(0, dtype=np.intp)
        if p >= 1.0:
            return np.arange(m)
        # Gaps between losses are geometric(p): first index gap - 1, then the sums. Draw a
        # generous batch and more until past the end, so the number drawn follows the stream
        # alone (never the robots' state).
        batch = int(m * p + 6.0 * np.sqrt(m * p * (1.0 - p))) + 16
        gaps = self.rng.geometric(p, size=batch)
        while gaps.sum() < m:
            gaps = np.concatenate((gaps, self.rng.geometric(p, size=batch)))
        index = np.cumsum(gaps) - 1
        return index[: np.searchsorted(index, m)].astype(np.intp)

    def send(
        self, tick: int, robots: np.ndarray, partition: Partition, readings: np.ndarray
    ) -> None:
        """This period's readings leave the sensors.

        Args:
            tick: The control tick.
            robots: True robot positions, which the sensors range to. Shape (n, 2) [m].
            partition: The sensors' true cells (each sensor's nearest robot) and their sums.
            readings: Each sensor's reading this period (0 for a dropped sensor). Shape (m,).
        """
        assignment, m = partition.assignment, len(partition.assignment)
        lost = self.lost_sensors(m)
        silent = missing = np.zeros(0, dtype=np.intp)
        if self.sensor_range is not None:
            dx = self._x - robots[:, 0][assignment]  # two plain gathers (see __init__)
            dy = self._y - robots[:, 1][assignment]
            far = dx * dx + dy * dy > self.sensor_range**2
            silent = np.flatnonzero(far)
            if len(silent):
                lost = lost[~far[lost]]  # a reading never sent is not lost
                # The silent and the lost, sorted, by a mask: union1d sorts (or hashes) them.
                far[lost] = True
                missing = np.flatnonzero(far)
        sent_count = np.bincount(assignment, minlength=self.n)
        if len(silent):
            sent_count -= np.bincount(assignment[silent], minlength=self.n)
        lost_count = np.bincount(assignment[lost], minlength=self.n)
        self.sent += m - len(silent)
        self.lost += len(lost)
        self.unreported += len(silent)
        if not len(silent):
            missing = lost
        mass, moment = self._received_sums(partition, readings, missing)
        packet = _Packet(tick, mass, moment, sent_count - lost_count)
        self._in_flight.append(packet)

    def _received_sums(
        self, partition: Partition, readings: np.ndarray, missing: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Per robot, the mass and first moment of the readings that got through."""
        assignment, n = partition.assignment, self.n
        if 2 * len(missing) > len(assignment):  # most are missing: sum the rest directly
            kept = np.ones(len(assignment), dtype=bool)
            kept[missing] = False
            return _sums(assignment, readings, self._x, self._y, np.flatnonzero(kept), n)
        # The true sums from the partition, which holds them already: mass = M_i / Delta A
        # and first moment = mass * p_i* (0 for a massless cell, whatever its centroid).
        true_mass = partition.masses / self.cell_area
        true_moment = true_mass[:, None] * partition.centroids
        if not len(missing):
            return true_mass, true_moment
        lost_mass, lost_moment = _sums(assignment, readings, self._x, self._y, missing, n)
        mass = true_mass - lost_mass
        # All of a cell's gas missing: exactly no mass, not the few ulps the subtraction left.
        cancelled = mass <= _CANCELLED * true_mass
        mass[cancelled] = 0.0
        moment = true_moment - lost_moment
        moment[cancelled] = 0.0
        return mass, moment

    def receive(self, tick: int, robots: np.ndarray) -> CellBeliefs:
        """What has arrived by this tick, on top of what each robot believed before.

        A robot that received no reading this period (all lost, none in range, an empty cell,
        or nothing arrived yet under the delay) keeps what it last believed: its last
        workload and centroid, which age. One that never received any holds still (its own
        position) with workload 0.

        Args:
            tick: The control tick.
            robots: Measured robot positions, the centroid of a robot with no mass believed.
                Shape (n, 2) [m].
        """
        while self._in_flight and self._in_flight[0].sent + self.delay <= tick:
            packet = self._in_flight.popleft()
            got = packet.arrived > 0
            self.mass[got] = packet.mass[got]
            self.stamps[got] = packet.sent
            has_mass = got & (packet.mass > 0.0)
            self.centroid[got] = np.nan  # received, but all zero: no centroid (eq. 7's 0/0)
            self.centroid[has_mass] = packet.moment[has_mass] / packet.mass[has_mass, None]
        centroids = np.where(np.isnan(self.centroid), robots, self.centroid)
        return CellBeliefs(self.mass.copy(), centroids, self.stamps.copy())


def _sums(
    assignment: np.ndarray,
    readings: np.ndarray,
    x: np.ndarray,
    y: np.ndarray,
    index: np.ndarray,
    n: int,
) -> tuple[np.ndarray, np.ndarray]:
    """Mass and first moment per robot of the readings of the sensors ``index``.

    Args:
        assignment: Each sensor's robot. Shape (m,) int.
        readings: Shape (m,) [density].
        x, y: Sensor coordinates. Each shape (m,) [m].
        index: The sensors summed. Shape (k,) int.
        n: Number of robots.

    Returns:
        (mass (n,) [density], first moment (n, 2) [density m]).
    """
    phi = readings[index]
    # Zero readings add nothing to either sum: only the positive ones are gathered.
    index = index[phi > 0.0]
    phi = readings[index]
    cells = assignment[index]
    mass = np.bincount(cells, weights=phi, minlength=n)
    moment = np.column_stack(
        (
            np.bincount(cells, weights=phi * x[index], minlength=n),
            np.bincount(cells, weights=phi * y[index], minlength=n),
        )
    )
    return mass, moment
