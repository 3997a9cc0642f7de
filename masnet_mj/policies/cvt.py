"""Algorithm 1 (discrete CVT): every robot drives to its sensors' density-weighted centroid."""

from __future__ import annotations

import numpy as np

from masnet_mj.policies.base import Decision, Observation, Policy
from masnet_mj.policies.targets import cvt_targets


class CvtPolicy(Policy):
    """``policy.algorithm = "cvt"``: the target of robot i is p_i* of eq. 7."""

    def decide(self, observation: Observation, rng: np.random.Generator) -> Decision:
        return Decision(cvt_targets(observation.partition.centroids))
