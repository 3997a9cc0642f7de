"""How the job of cleaning goes: time to clean and each robot's idle time, from the ticks.

Definitions and formulas: ``docs/metrics.md`` ("The job of cleaning").
"""

from __future__ import annotations

from typing import Any

import numpy as np

from masnet_mj.tick import TickState


class JobMeter:
    """Observes every tick; :meth:`summary` gives the job's figures.

    A tick stands for the control period that follows it (the final tick for none). The job
    lasts from tick 0 to the clean tick k_c (the first from which every sensor stays below the
    threshold to the end), or to the run's end K when it ends dirty; a robot is idle in a
    period of the job when it works and no sensor of its cell reads gas above the threshold.

    Args:
        n_robots: Robots.
        period: Control period [s].
    """

    def __init__(self, n_robots: int, period: float) -> None:
        self.period = period
        # Counted in whole ticks and scaled once: a sum of periods drifts (see schedule.py).
        self.idle_ticks = np.zeros(n_robots, dtype=np.int64)
        self.periods = 0  # periods observed (ticks but the final one)
        #: The first tick of the current clean stretch, its time [s] and the idle ticks before
        #: it; None while dirty.
        self.clean: tuple[int, float, np.ndarray] | None = None
        self.last_time = 0.0  # the last tick's time [s]: the run's length so far

    def __call__(self, state: TickState) -> None:
        # Every reading is thresholded: a sensor below s0 reads exactly 0.
        if np.any(state.readings > 0.0):
            self.clean = None
        elif self.clean is None:
            self.clean = (state.tick, state.time, self.idle_ticks.copy())
        self.last_time = state.time
        if not state.final:
            idle = state.partition.masses <= 0.0
            if state.working is not None:
                idle &= state.working  # a failed (or not yet joined) robot is down, not idle
            self.idle_ticks += idle
            self.periods += 1

    def summary(self) -> dict[str, Any]:
        """``time_to_clean`` [s] (None if the run ends dirty); ``job_time`` [s], the job's
        length (``time_to_clean``, else the run's); ``idle_time`` [s] per robot and its mean,
        counted within the job only; ``idle_fraction`` per robot and its mean, idle time over
        the job's length (None for a job of length 0: clean from the start)."""
        # (Times are the ticks' own, tick / rate, as every row's.)
        if self.clean is None:
            job_ticks, job_time, idle_ticks = self.periods, self.last_time, self.idle_ticks
        else:
            job_ticks, job_time, idle_ticks = self.clean
        idle = idle_ticks * self.period
        # A job of no period (clean at tick 0) has no fraction: 0 / 0.
        fraction = idle_ticks / job_ticks if job_ticks > 0 else None
        return {
            "time_to_clean": None if self.clean is None else job_time,
            "job_time": job_time,
            "idle_time": idle.tolist(),
            "idle_time_mean": float(idle.mean()) if len(idle) else 0.0,
            "idle_fraction": None if fraction is None else fraction.tolist(),
            "idle_fraction_mean": (
                None if fraction is None or not len(fraction) else float(fraction.mean())
            ),
        }
