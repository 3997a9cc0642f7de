"""The field-model interface: what the sensors read, and how the gas changes between ticks.

The loop reads the sensors through :meth:`FieldModel.read` once per tick and, after the physics
steps, lets the model advance by one control period with :meth:`FieldModel.advance`. A model is
one class with one method to implement (:meth:`~FieldModel.read`); a gas that evolves also
overrides :meth:`~FieldModel.advance` and may report per-tick figures (:meth:`~FieldModel.extra`)
and summary figures (:meth:`~FieldModel.summary`). Plain numpy: models import neither MuJoCo nor
Rerun.
"""

from __future__ import annotations

import abc
from typing import Any

import numpy as np

from masnet_mj.tick import DensitySample


class FieldModel(abc.ABC):
    """The gas density phi on the arena and what the static sensors read of it.

    Attributes:
        static: Whether :meth:`read` returns the same readings at every tick (the loop then
            reads once and lets the partition tracker skip the readings).
        evolves: Whether the gas is a state that changes by itself and is removed (the loop
            then measures the job of cleaning, :class:`~masnet_mj.fields.JobMeter`).
    """

    static: bool = False
    evolves: bool = False

    def reset(self, sources: np.ndarray) -> None:  # noqa: B027 - a hook, empty by default
        """Start a run: the gas as it stands at time 0 with the sources at ``sources``.

        Args:
            sources: Source positions. Shape (s, 2) [m].
        """

    @abc.abstractmethod
    def read(self, sources: np.ndarray, noise_rng: np.random.Generator | None) -> np.ndarray:
        """What each sensor reports now, thresholded.

        Args:
            sources: Source positions this tick. Shape (s, 2) [m].
            noise_rng: The noise stream, or None for noiseless readings.

        Returns:
            Readings, in the order of :func:`masnet_mj.layout.sensor_positions`. Shape (m,)
            [density].
        """

    def advance(  # noqa: B027 - a hook: a fixed field does not change
        self, dt: float, sources: np.ndarray, robots: np.ndarray, working: np.ndarray
    ) -> None:
        """Let the gas evolve over one control period.

        Args:
            dt: Control period [s].
            sources: Source positions during the period. Shape (s, 2) [m].
            robots: Robot positions at the end of the period. Shape (n, 2) [m].
            working: Which robots work (a failed robot does not spray). Shape (n,) bool.
        """

    def snapshot(self, sources: np.ndarray, tick: int) -> DensitySample | None:
        """The density for observers at ``tick``, or None if it has not changed to show."""
        return None

    def extra(self) -> dict[str, float]:
        """Per-tick figures of the model (columns of the run's series); none by default."""
        return {}

    def summary(self) -> dict[str, Any]:
        """Summary figures of the whole run; none by default."""
        return {}
