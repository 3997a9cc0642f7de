"""Reference shaping between the policy's targets and the PD law.

A :class:`ReferenceFilter` turns the targets of a tick into the reference the PD law tracks.
``safety = "none"`` is :class:`PassThrough`: the reference is the target itself, at rest.
"""

from __future__ import annotations

import abc
from typing import NamedTuple

import numpy as np


class Reference(NamedTuple):
    """What the PD law tracks this tick.

    Attributes:
        positions: Reference positions r. Shape (n, 2) [m].
        velocities: Reference velocities dr/dt. Shape (n, 2) [m/s].
        failed: True when the filter could not solve and fell back to holding positions.
        solve_ms: Wall time of the filter for this tick [ms].
    """

    positions: np.ndarray
    velocities: np.ndarray
    failed: bool
    solve_ms: float


class ReferenceFilter(abc.ABC):
    """Base of the reference filters: one method to implement."""

    @abc.abstractmethod
    def filter(
        self, positions: np.ndarray, velocities: np.ndarray, targets: np.ndarray, gains: np.ndarray
    ) -> Reference:
        """Shape this tick's reference.

        Args:
            positions: Robot positions p. Shape (n, 2) [m].
            velocities: Robot velocities. Shape (n, 2) [m/s].
            targets: The policy's targets. Shape (n, 2) [m].
            gains: The policy's factor on kp per robot (1 for CVT). Shape (n,).
        """


class PassThrough(ReferenceFilter):
    """No shaping: the PD law tracks the target itself, with zero reference velocity."""

    def filter(
        self, positions: np.ndarray, velocities: np.ndarray, targets: np.ndarray, gains: np.ndarray
    ) -> Reference:
        return Reference(
            positions=targets, velocities=np.zeros_like(targets), failed=False, solve_ms=0.0
        )
