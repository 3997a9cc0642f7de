"""Algorithm 1 (discrete CVT): every robot drives to its sensors' density-weighted centroid."""

from __future__ import annotations

import functools

import numpy as np

from masnet_mj.policies.base import Decision, Observation, Policy
from masnet_mj.policies.targets import Targets, cvt_targets


class CvtPolicy(Policy):
    """``policy.algorithm = "cvt"``: the target of robot i is p_i* of eq. 7 (over a
    ``[network]``, the centroid of the readings that reached it)."""

    reads_network = True

    reads = frozenset()  # no other policy key

    def decide(self, observation: Observation, rng: np.random.Generator) -> Decision:
        centroids = observation.partition.centroids
        gains, modes, leaders = _constant_columns(len(centroids))
        # cvt_targets(centroids), with its three constant arrays made once per robot count
        # (read-only, so that sharing them between ticks cannot change one tick's state).
        return Decision(Targets(centroids.copy(), gains, modes, leaders))


@functools.lru_cache(maxsize=8)
def _constant_columns(n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """cvt_targets' gains, modes and leaders for n robots, read-only."""
    targets = cvt_targets(np.zeros((n, 2)))
    columns = (targets.gains, targets.modes, targets.leaders)
    for column in columns:
        column.flags.writeable = False
    return columns
