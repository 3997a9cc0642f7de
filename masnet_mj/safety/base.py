"""The reference a filter hands the PD law, the one-method base of the filters, and the two
references that need no solver: the target itself, and holding still.

Plain numpy: neither mujoco nor mink is imported here.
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
        closest: The smallest centre distance of two robots at the positions this call was
            given [m], where the filter measured every pair with
            :func:`~masnet_mj.metrics.min_pair_distance`'s arithmetic (the loop then reuses
            the float); None where it did not.
    """

    positions: np.ndarray
    velocities: np.ndarray
    failed: bool
    solve_ms: float
    closest: float | None = None


class ReferenceFilter(abc.ABC):
    """Base of the reference filters: one method to implement, two hooks."""

    def reset(self) -> None:  # noqa: B027 - a hook, deliberately empty by default
        """Every robot takes part again (called at the start of every run)."""

    def remove(self, robot: int) -> None:  # noqa: B027 - a hook, deliberately empty by default
        """Robot ``robot`` was removed from the scene (a fault): nobody keeps clear of it."""

    def drive(self, driven: np.ndarray) -> None:  # noqa: B027 - a hook, deliberately empty
        """Which robots follow their references from this tick on (their motors run), shape
        (n,) bool. The others coast (a failed robot, one that has not joined yet): obstacles
        that a filter keeps clear of where they will be, without steering them. Called at every
        tick of a run with faults; :meth:`reset` drives every robot again."""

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


def hold(positions: np.ndarray, solve_ms: float) -> Reference:
    """The fallback reference: every robot holds where it is, at rest (``failed=True``).

    The PD law then brakes each robot to a stop, which is safe whatever made the solve fail.

    Args:
        positions: Robot positions p. Shape (n, 2) [m]; copied, not kept.
        solve_ms: Wall time spent before giving up [ms].
    """
    return Reference(
        positions=positions.copy(),
        velocities=np.zeros_like(positions),
        failed=True,
        solve_ms=solve_ms,
    )
