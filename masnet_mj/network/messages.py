"""Robot to robot: each period every robot tells its linked neighbours where it is and what it
believes its workload is (Algorithm 2 reads no neighbour's decision, so none is carried).

The links of a period are the paper's (section 3): the eternal links, held during the task
(or, with ``network.eternal_in_range``, only while the pair is within ``network.robot_range``),
and the temporary links between Voronoi neighbours, only within ``network.robot_range``; a
link that a ``links_fail`` fault took down carries nothing. One message per direction per link
per period, lost with probability ``network.link_loss``, arrives ``network.delay`` later; a
robot keeps, per sender, the last message that arrived. Per-pair state is in dense (n, n)
arrays [receiver, sender], the messages in flight in flat arrays: no object per robot. Plain
numpy.
"""

from __future__ import annotations

from collections import deque
from typing import NamedTuple

import numpy as np

from masnet_mj.network.knowledge import Knowledge
from masnet_mj.voronoi import VoronoiDiagram
from masnet_mj.voronoi_ridges import RidgeMemo


class _Batch(NamedTuple):
    """One period's messages that were not lost, in flight."""

    sent: int  # tick
    receivers: np.ndarray  # (k,) int
    senders: np.ndarray  # (k,) int
    positions: np.ndarray  # (k, 2) [m], the sender's when it sent
    workloads: np.ndarray  # (k,), the sender's belief when it sent


class MessageChannel:
    """The robots' messages to one another, and what each robot holds of the others.

    Args:
        n_robots: n.
        eternal_links: The policy's eternal links. Shape (e, 2) int.
        arena_size: Side of the arena, for the Voronoi neighbours [m].
        link_loss: Probability a message is lost, in [0, 1].
        robot_range: Robot-to-robot radius [m]; None: any distance.
        eternal_in_range: Whether the eternal links too carry only within ``robot_range``.
        delay_ticks: Control periods between sending and arrival (>= 0).
        rng: The losses' own stream.
    """

    def __init__(
        self,
        n_robots: int,
        eternal_links: np.ndarray,
        arena_size: float,
        *,
        link_loss: float,
        robot_range: float | None,
        eternal_in_range: bool,
        delay_ticks: int,
        rng: np.random.Generator,
    ) -> None:
        n = self.n = n_robots
        self.eternal = np.asarray(eternal_links, dtype=np.intp).reshape(-1, 2)
        self.arena_size = arena_size
        self.link_loss, self.robot_range = link_loss, robot_range
        self.eternal_in_range, self.delay, self.rng = eternal_in_range, delay_ticks, rng
        self._in_flight: deque[_Batch] = deque()
        self.positions = np.zeros((n, n, 2))
        self.workloads = np.zeros((n, n))
        #: Tick of the message each robot holds from each other; -1: none yet. Shape (n, n).
        self.stamps = np.full((n, n), -1, dtype=np.int64)
        self._diagonal = np.arange(n)
        self._adjacency = np.eye(n, dtype=bool)
        #: Counts over the run: messages sent and lost.
        self.sent = self.lost = 0
        # The last exchange's links, and which direction of each had been heard from.
        none = np.zeros(0, dtype=bool)
        self._acted: tuple[np.ndarray, tuple[np.ndarray, np.ndarray]] = (
            np.zeros((0, 2), dtype=np.intp),
            (none, none),
        )

    def links(
        self, robots: np.ndarray, links_up: np.ndarray | None, memo: RidgeMemo | None
    ) -> tuple[np.ndarray, np.ndarray]:
        """This period's links (pairs i < j) and, among them, the temporary ones.

        Args:
            robots: True robot positions (the radios' distance). Shape (n, 2) [m].
            links_up: Which links a fault leaves up, or None. Shape (n, n) bool.
            memo: The run's memo of the robots' Voronoi ridges.

        Returns:
            (links (p, 2) int, temporary links (t, 2) int).
        """
        temporary = VoronoiDiagram(robots, self.arena_size, memo=memo).neighbours
        eternal = self.eternal
        if self.robot_range is not None:
            temporary = temporary[self._in_range(robots, temporary)]
            if self.eternal_in_range:
                eternal = eternal[self._in_range(robots, eternal)]
        # The union of two sets of pairs i < j, as one integer per pair (a 1-D unique sorts
        # plain integers, far faster than unique rows).
        n = self.n
        keys = np.union1d(eternal[:, 0] * n + eternal[:, 1], temporary[:, 0] * n + temporary[:, 1])
        pairs = np.column_stack((keys // n, keys % n))
        if links_up is not None:
            pairs = pairs[links_up[pairs[:, 0], pairs[:, 1]]]
        return pairs.reshape(-1, 2), temporary

    def _in_range(self, robots: np.ndarray, pairs: np.ndarray) -> np.ndarray:
        assert self.robot_range is not None
        offset = robots[pairs[:, 0]] - robots[pairs[:, 1]]
        return np.einsum("ij,ij->i", offset, offset) <= self.robot_range**2

    def exchange(
        self,
        tick: int,
        robots: np.ndarray,
        workloads: np.ndarray,
        links_up: np.ndarray | None = None,
        memo: RidgeMemo | None = None,
    ) -> Knowledge:
        """This period's messages leave; those due arrive; each robot's knowledge after them.

        Args:
            tick: The control tick.
            robots: Measured robot positions, which every robot sends. Shape (n, 2) [m].
            workloads: Each robot's believed workload, which it sends. Shape (n,).
            links_up: Which links a fault leaves up, or None. Shape (n, n) bool.
            memo: The run's memo of the robots' Voronoi ridges.
        """
        pairs, temporary = self.links(robots, links_up, memo)
        senders = np.concatenate((pairs[:, 0], pairs[:, 1]))
        receivers = np.concatenate((pairs[:, 1], pairs[:, 0]))
        # One draw per message whatever the loss, so the stream follows the links alone.
        kept = self.rng.random(len(senders)) >= self.link_loss
        self.sent += len(senders)
        self.lost += int(len(senders) - np.count_nonzero(kept))
        senders, receivers = senders[kept], receivers[kept]
        self._in_flight.append(
            _Batch(tick, receivers, senders, robots[senders], workloads[senders])
        )
        while self._in_flight and self._in_flight[0].sent + self.delay <= tick:
            batch = self._in_flight.popleft()
            # Batches arrive in the order sent and one period holds one message per direction
            # per link, so a later batch always carries newer news.
            self.positions[batch.receivers, batch.senders] = batch.positions
            self.workloads[batch.receivers, batch.senders] = batch.workloads
            self.stamps[batch.receivers, batch.senders] = batch.sent
        own = self._diagonal
        self.positions[own, own] = robots
        self.workloads[own, own] = workloads
        self.stamps[own, own] = tick
        # The adjacency array is kept between ticks and only last tick's links cleared: O(links)
        # a tick rather than O(n^2). The policy reads it within the tick only.
        adjacency = self._adjacency
        last, _ = self._acted
        adjacency[last[:, 0], last[:, 1]] = adjacency[last[:, 1], last[:, 0]] = False
        heard = (
            self.stamps[pairs[:, 0], pairs[:, 1]] >= 0,
            self.stamps[pairs[:, 1], pairs[:, 0]] >= 0,
        )
        adjacency[pairs[heard[0], 0], pairs[heard[0], 1]] = True  # 0 heard from 1
        adjacency[pairs[heard[1], 1], pairs[heard[1], 0]] = True  # 1 heard from 0
        self._acted = pairs, heard
        return Knowledge(self.positions, self.workloads, adjacency, temporary)

    def ages(self, tick: int) -> np.ndarray:
        """Age in ticks of what each robot holds of each neighbour it acted on this tick
        (the last :meth:`exchange`'s adjacency, the diagonal aside). Shape (k,) int."""
        pairs, heard = self._acted
        forward = tick - self.stamps[pairs[heard[0], 0], pairs[heard[0], 1]]
        backward = tick - self.stamps[pairs[heard[1], 1], pairs[heard[1], 0]]
        return np.concatenate((forward, backward))
