"""The MAS-net as a network: what reaches each robot, and its counts over a run.

A tick runs the two channels in the order the information flows: the sensors' readings of
this period leave and those due arrive (:class:`~masnet_mj.network.readings.ReadingChannel`),
so each robot has its believed cell, centroid and workload; then each robot sends its
position and believed workload to its linked neighbours and the messages due arrive
(:class:`~masnet_mj.network.messages.MessageChannel`). The policy then decides from the
believed partition and the :class:`~masnet_mj.network.Knowledge`; the metrics keep measuring
the true partition. See docs/network.md. Plain numpy.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from masnet_mj import streams
from masnet_mj.metrics import workload_imbalance
from masnet_mj.network.knowledge import Knowledge
from masnet_mj.network.messages import MessageChannel
from masnet_mj.network.readings import ReadingChannel
from masnet_mj.partition import Partition
from masnet_mj.voronoi_ridges import RidgeMemo

if TYPE_CHECKING:
    from masnet_mj.scenario import Scenario


def delay_ticks(delay: float, rate: float, n_ticks: int) -> int:
    """Control periods a message is in flight: it is read at the first tick at or after its
    sending plus ``delay`` [s] (a delay under one period still costs one). A delay beyond the
    run is the run's length plus one: nothing arrives. The 1e-9 absorbs the rounding of
    decimal inputs (0.1 s x 50 Hz is 5 periods, not 6)."""
    periods = delay * rate
    if not periods < n_ticks + 1:
        return n_ticks + 1
    return max(0, math.ceil(periods - 1e-9))


class NetworkModel:
    """One run's network: its channels, its streams, its counts.

    Args:
        scenario: The scenario (``[network]``, the control rate, the seed).
        sensors: Sensor positions q_j. Shape (m, 2) [m].
        cell_area: Delta A [m^2].
        eternal_links: The policy's eternal links. Shape (e, 2) int.
        messages: Whether the robots message one another (a policy that reads its
            neighbours, ``uses_graph``); CVT's robots do not.
    """

    def __init__(
        self,
        scenario: Scenario,
        sensors: np.ndarray,
        cell_area: float,
        eternal_links: np.ndarray,
        *,
        messages: bool,
    ) -> None:
        net, n = scenario.network, scenario.robots.count
        self.rate = scenario.control.rate
        self.cell_area = cell_area
        self.delay = delay_ticks(net.delay, self.rate, scenario.n_ticks)
        seed = scenario.resolved_seed(net.seed)
        self.readings = ReadingChannel(
            sensors,
            cell_area,
            n,
            loss=net.loss,
            sensor_range=net.sensor_range,
            delay_ticks=self.delay,
            rng=streams.stream(seed, streams.READINGS),
        )
        self.messages: MessageChannel | None = None
        if messages:
            self.messages = MessageChannel(
                n,
                eternal_links,
                scenario.arena_size,
                link_loss=net.link_loss,
                robot_range=net.robot_range,
                eternal_in_range=net.eternal_in_range,
                delay_ticks=self.delay,
                rng=streams.stream(seed, streams.LINKS),
            )
        #: Each robot's believed workload M_i after the last tick. Shape (n,).
        self.believed_workloads = np.zeros(n)
        # Ages of the information acted on [ticks]: sums, counts and largest, per channel.
        self._ages = {"reading": [0, 0, 0], "message": [0, 0, 0]}
        self._before = (0, 0)  # the run's lost readings and messages before the last tick

    def observe(
        self,
        tick: int,
        robots: np.ndarray,
        partition: Partition,
        readings: np.ndarray,
        links_up: np.ndarray | None = None,
        memo: RidgeMemo | None = None,
    ) -> tuple[Partition, Knowledge | None]:
        """One period of the network: what each robot believes at this tick.

        Args:
            tick: The control tick.
            robots: Measured robot positions (each robot knows its own). Shape (n, 2) [m].
            partition: The sensors' true cells this tick.
            readings: The sensors' readings this tick (0 for a dropped sensor). Shape (m,).
            links_up: Which robot links a fault leaves up, or None. Shape (n, n) bool.
            memo: The run's memo of the robots' Voronoi ridges.

        Returns:
            The believed partition (the sensors' true assignment, each robot's believed
            workload M_i and centroid), and the knowledge of the neighbours (None when the
            robots do not message one another).
        """
        self._before = (self.readings.lost, 0 if self.messages is None else self.messages.lost)
        self.readings.send(tick, robots, partition, readings)
        cells = self.readings.receive(tick, robots)
        workloads = cells.masses * self.cell_area
        self.believed_workloads = workloads
        self._count("reading", tick - cells.stamps[cells.stamps >= 0])
        believed = Partition(partition.assignment, workloads, cells.centroids)
        if self.messages is None:
            return believed, None
        knowledge = self.messages.exchange(tick, robots, workloads, links_up, memo)
        self._count("message", self.messages.ages(tick))
        return believed, knowledge

    def _count(self, channel: str, ages: np.ndarray) -> None:
        if len(ages):
            tally = self._ages[channel]
            tally[0] += int(ages.sum())
            tally[1] += len(ages)
            tally[2] = max(tally[2], int(ages.max()))

    def extra(self, true_masses: np.ndarray) -> dict[str, float]:
        """This tick's columns beside the true ones: H2 of the believed workloads, their mean
        relative error (mean |believed - true| over mean true; 0 with no gas), and the readings
        and messages lost this tick."""
        believed = self.believed_workloads
        scale = float(np.mean(true_masses))
        error = float(np.mean(np.abs(believed - true_masses))) / scale if scale > 0 else 0.0
        messages = 0 if self.messages is None else self.messages.lost
        return {
            "h2_believed": workload_imbalance(believed),
            "workload_belief_error": error,
            "readings_lost": float(self.readings.lost - self._before[0]),
            "messages_lost": float(messages - self._before[1]),
        }

    def summary(self) -> dict[str, Any]:
        """The ``network`` object of ``summary.json``: the counts and the ages [s]."""
        r, m = self.readings, self.messages
        out: dict[str, Any] = {
            "delay_ticks": self.delay,
            "readings_sent": r.sent,
            "readings_lost": r.lost,
            "readings_unreported": r.unreported,
            "readings_lost_fraction": r.lost / r.sent if r.sent else 0.0,
            "messages_sent": 0 if m is None else m.sent,
            "messages_lost": 0 if m is None else m.lost,
            "messages_lost_fraction": m.lost / m.sent if m is not None and m.sent else 0.0,
        }
        for channel, (total, count, largest) in self._ages.items():
            # No information acted on at all (nothing ever arrived): no age to report.
            out[f"{channel}_age_mean_s"] = total / count / self.rate if count else None
            out[f"{channel}_age_max_s"] = largest / self.rate if count else None
        out["believed_workloads_final"] = self.believed_workloads.tolist()
        return out
