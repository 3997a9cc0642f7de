"""A first-order low-pass filter on a policy's targets, weighted by gain. Plain numpy.

The PD force of eq. 8 toward a target x with gain g is kp g (x - p) - kd v: linear in g x and g.
Filtering g x and g with the same exponential moving average, and tracking the target
(filtered g x) / (filtered g) at gain (filtered g), therefore gives the moving average of the
forces the unfiltered targets would have given at the current position. A policy that switches
targets at random every tick (Algorithm 2) keeps its mean force, hence its mean dynamics and
equilibria, while the tick-to-tick switching is averaged out.
"""

from __future__ import annotations

import math

import numpy as np

from masnet_mj.policies.targets import Targets


class TargetSmoother:
    """Exponential moving average of gain-weighted targets, time constant ``tau``.

    Args:
        tau: Time constant [s]; 0 passes the targets through unchanged.
        period: Control period [s].
    """

    def __init__(self, tau: float, period: float) -> None:
        # The exact discretisation of d/dt y = (u - y) / tau over one period.
        self.alpha = 1.0 - math.exp(-period / tau) if tau > 0 else 1.0
        self._gains: np.ndarray | None = None
        self._weighted: np.ndarray | None = None

    def reset(self) -> None:
        """Forget the past: the next targets pass through unchanged."""
        self._gains = self._weighted = None

    def smooth(self, targets: Targets) -> Targets:
        """This tick's targets, filtered. Modes and leaders are this tick's, unfiltered."""
        if self.alpha >= 1.0:
            return targets
        weighted = targets.gains[:, None] * targets.positions
        if self._gains is None or self._weighted is None:
            self._gains, self._weighted = targets.gains.copy(), weighted
        else:
            self._gains += self.alpha * (targets.gains - self._gains)
            self._weighted += self.alpha * (weighted - self._weighted)
        # Every gain is positive (1 or the encroach gain), so the filtered gain is too.
        return targets._replace(
            positions=self._weighted / self._gains[:, None], gains=self._gains.copy()
        )
