"""What has reached each robot from the others: the policy's view of its neighbours.

Robot i knows of robot j only what j's last message to i that arrived carried: j's position
and believed workload when j sent it, and when that was. :class:`Knowledge` holds it for every
pair at once, in dense (n, n) arrays indexed [receiver, sender], so that a policy reads a whole
row per robot without a Python object per robot. Plain numpy.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np


class Knowledge(NamedTuple):
    """Each robot's knowledge of the others this tick. Arrays must not be modified, and hold
    this tick's knowledge only: the channel updates them in place at the next exchange.

    Attributes:
        positions: positions[i, j] is where robot i believes robot j is: the position j's
            last message to i that arrived carried; its own measured position on the diagonal.
            Shape (n, n, 2) [m].
        workloads: workloads[i, j] is the workload M_j robot i believes j has (the one j
            believed when it sent that message); its own believed workload on the diagonal.
            Shape (n, n).
        adjacency: Robot i's neighbours this tick: the links that carry messages now (eternal
            links, temporary links within ``network.robot_range``, up under the faults) to a
            robot i has heard from at least once; True on the diagonal. Shape (n, n) bool.
        temporary_links: This tick's temporary links: Voronoi neighbours within
            ``network.robot_range`` (every one without it). Shape (p, 2) int, i < j.
    """

    positions: np.ndarray
    workloads: np.ndarray
    adjacency: np.ndarray
    temporary_links: np.ndarray

    def leader_positions(self, leaders: np.ndarray) -> np.ndarray:
        """Where each robot believes its leader is: positions[i, leaders[i]].

        Args:
            leaders: One robot index per robot (its own index for no leader). Shape (n,) int.

        Returns:
            Shape (n, 2) [m]; a robot's own position where it is its own leader.
        """
        return self.positions[np.arange(len(leaders)), leaders]

    def leader_workloads(self, leaders: np.ndarray) -> np.ndarray:
        """The workload each robot believes its leader has: workloads[i, leaders[i]]. Shape (n,)."""
        return self.workloads[np.arange(len(leaders)), leaders]
