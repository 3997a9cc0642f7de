"""Scheduled times on the control ticks: one rule, applied once, for every time a scenario names.

A scenario names times in seconds (``duration``, a fault's ``time``, ``gas.leak_until``,
``policy.decision_period``); the loop counts control ticks, k = 0, 1, 2, ... at t_k = k / rate.
A scheduled time t [s] is the tick

    k(t) = floor(t * rate + 1/2)

the nearest tick, a half rounding up (later). It is computed once, when the schedule is made,
and the loop compares integer tick counts from then on, never a clock that sums the period:
such a clock drifts (after 250 periods of 0.02 s it reads 4.999999999999981 < 5.0) and an event
"at 5 s" happens one tick late, a leak "until 5 s" runs 251 periods instead of 250. A time on
the tick grid is its own tick whatever the rounding of ``t * rate``; any other time moves by
at most half a control period. Plain Python.
"""

from __future__ import annotations

import math


def tick_of(time: float, rate: float) -> int:
    """The control tick of a scheduled time: the nearest one, a half rounding up.

    Args:
        time: A scheduled time [s], >= 0 and finite.
        rate: Control rate [Hz], > 0.

    Returns:
        k(t) = floor(t rate + 1/2) >= 0.
    """
    return math.floor(time * rate + 0.5)


__all__ = ["tick_of"]
