"""How the job of cleaning goes: time to clean and each robot's idle time, from the ticks."""

from __future__ import annotations

from typing import Any

import numpy as np

from masnet_mj.tick import TickState


class JobMeter:
    """Observes every tick; :meth:`summary` gives the job's figures.

    A tick stands for the control period that follows it (the final tick for none).

    Args:
        n_robots: Robots.
        period: Control period [s].
    """

    def __init__(self, n_robots: int, period: float) -> None:
        self.period = period
        # Counted in whole ticks and scaled once: a sum of periods drifts (see schedule.py).
        self.idle_ticks = np.zeros(n_robots, dtype=np.int64)
        #: Time of the first tick of the current clean stretch; None while dirty.
        self.clean_since: float | None = None

    def __call__(self, state: TickState) -> None:
        # Every reading is thresholded: a sensor below s0 reads exactly 0.
        if np.any(state.readings > 0.0):
            self.clean_since = None
        elif self.clean_since is None:
            self.clean_since = state.time
        if not state.final:
            idle = state.partition.masses <= 0.0
            if state.working is not None:
                idle &= state.working  # a failed (or not yet joined) robot is down, not idle
            self.idle_ticks += idle

    def summary(self) -> dict[str, Any]:
        """``time_to_clean`` [s]: the first tick from which every sensor stays below the
        threshold to the end (None if the run ends dirty); ``idle_time`` [s] per robot: time
        working with no gas above the threshold in its cell."""
        idle = self.idle_ticks * self.period
        return {
            "time_to_clean": self.clean_since,
            "idle_time": idle.tolist(),
            "idle_time_mean": float(idle.mean()) if len(idle) else 0.0,
        }
