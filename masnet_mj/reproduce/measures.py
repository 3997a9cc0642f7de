"""What a claim measures in one run, from its folder's arrays. Plain numpy (and scipy)."""

from __future__ import annotations

import numpy as np
from scipy.optimize import linear_sum_assignment

#: A robot is idle when its workload is below this fraction of the mean workload.
IDLE_FRACTION = 0.05
#: The tail over which oscillation is measured: the last fraction of the observed ticks.
TAIL_FRACTION = 0.25


def tail_rows(count: int, fraction: float = TAIL_FRACTION) -> slice:
    """The last ``fraction`` of ``count`` rows (at least two, for differences)."""
    return slice(max(0, count - max(2, int(np.ceil(fraction * count)))), count)


def idle_robots(workloads: np.ndarray) -> int:
    """How many robots' workloads are below :data:`IDLE_FRACTION` of the mean.

    Args:
        workloads: Shape (n,) [density · m^2].
    """
    mean = float(np.mean(workloads))
    # No work at all: nobody is idle relative to anybody.
    return 0 if mean <= 0 else int(np.sum(workloads < IDLE_FRACTION * mean))


def tail_workloads(workloads: np.ndarray) -> np.ndarray:
    """Each robot's mean workload over the tail. workloads: shape (T, n); returns shape (n,)."""
    return np.nanmean(workloads[tail_rows(len(workloads))], axis=0)


def robots_per_source(positions: np.ndarray, sources: np.ndarray) -> np.ndarray:
    """How many robots have each source as their nearest. Shapes (n, 2), (s, 2) [m] -> (s,)."""
    d = np.linalg.norm(positions[:, None, :] - sources[None, :, :], axis=2)
    return np.bincount(np.argmin(d, axis=1), minlength=len(sources))


def tail_speed(t: np.ndarray, positions: np.ndarray) -> float:
    """Mean robot speed over the tail [m/s]. t: shape (T,) [s]; positions: shape (T, n, 2) [m]."""
    rows = tail_rows(len(t))
    p, tt = positions[rows].astype(float), t[rows]
    steps = np.linalg.norm(np.diff(p, axis=0), axis=2)  # (T'-1, n)
    dt = np.diff(tt)[:, None]
    return float(np.mean(steps / dt))


def mode_switch_rate(t: np.ndarray, modes: np.ndarray) -> float:
    """Switches between CVT and encroaching mode per robot per second over the tail [1/s].

    Args:
        t: Shape (T,) [s].
        modes: Shape (T, n), 0 CVT and 1 encroaching.
    """
    rows = tail_rows(len(t))
    m, tt = modes[rows].astype(int), t[rows]
    span = float(tt[-1] - tt[0])
    switches = np.sum(np.diff(m, axis=0) != 0)
    return float(switches) / (m.shape[1] * span) if span > 0 else 0.0


def matched_distance(a: np.ndarray, b: np.ndarray) -> float:
    """Mean distance between two robot configurations matched one to one [m].

    The robots are matched by least total distance (the Hungarian method), so that two runs
    reaching the same configuration with the robots in other places count as the same.
    Shapes (n, 2), (n, 2) [m].
    """
    cost = np.linalg.norm(a[:, None, :] - b[None, :, :], axis=2)
    rows, cols = linear_sum_assignment(cost)
    return float(cost[rows, cols].mean())


__all__ = [
    "IDLE_FRACTION",
    "idle_robots",
    "matched_distance",
    "mode_switch_rate",
    "robots_per_source",
    "tail_speed",
    "tail_workloads",
]
