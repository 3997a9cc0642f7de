"""A dead band on a policy's targets: a robot close enough to its target holds still. Plain numpy.

A robot whose target is within ``distance`` of it is given its own position as the target, so
the PD law (eq. 8) only brakes it, and it keeps holding until the target is more than twice
that far away (hysteresis: without it a robot on the edge of the band would start and stop
every tick). With a target that moves continuously (the consensus's ``encroach = "expected"``
rule), every robot ends still within ``distance`` of where its rule would have it, which is the
paper's consensus "terminated or suppressed when the workload is averaged". Held robots keep
their mode and leader; only the target position changes.
"""

from __future__ import annotations

import numpy as np

from masnet_mj.policies.targets import Targets

#: A held robot starts again once its target is this many times ``distance`` away.
RELEASE_FACTOR = 2.0


class TargetHold:
    """Hold robots whose target is within ``distance`` [m]; 0 passes the targets through."""

    def __init__(self, distance: float) -> None:
        self.distance = distance
        self._holding: np.ndarray | None = None

    def reset(self) -> None:
        """Forget the past: no robot is holding."""
        self._holding = None

    def hold(self, targets: Targets, positions: np.ndarray) -> Targets:
        """This tick's targets with the holding robots' targets at their own positions.

        Args:
            targets: The policy's targets. Positions shape (n, 2) [m].
            positions: The robots' positions p_i. Shape (n, 2) [m].
        """
        if self.distance <= 0.0:
            return targets
        offset = targets.positions - positions
        distance = np.hypot(offset[:, 0], offset[:, 1])
        if self._holding is None or len(self._holding) != len(distance):
            self._holding = np.zeros(len(distance), dtype=bool)
        self._holding = np.where(
            self._holding, distance <= RELEASE_FACTOR * self.distance, distance < self.distance
        )
        held = np.where(self._holding[:, None], positions, targets.positions)
        return targets._replace(positions=held)

    @property
    def holding(self) -> np.ndarray | None:
        """Which robots held at the last tick. Shape (n,) bool, or None before the first."""
        return self._holding
