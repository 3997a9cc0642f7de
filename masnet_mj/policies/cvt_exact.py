"""The CVT baseline of the paper's reference [18]: exact cells, centroids from the known density.

The robots are assumed to know the density phi; each drives to the centroid of its exact
Voronoi cell, integrated over the cell's polygon. The sensors' partition only measures H1 and H2.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from masnet_mj.exact import exact_partition
from masnet_mj.policies.base import Decision, Observation, Policy
from masnet_mj.policies.targets import cvt_targets

if TYPE_CHECKING:
    from masnet_mj.scenario import Scenario


class ExactCvtPolicy(Policy):
    """``policy.algorithm = "cvt-exact"``: Lloyd's step on exact, integrated cells."""

    needs_plumes = True
    reads = frozenset()  # no other policy key

    def __init__(self, scenario: Scenario) -> None:
        super().__init__(scenario)
        self.amplitudes = np.array(scenario.source_amplitudes())
        self.decays = np.array(scenario.source_decays())
        self.threshold = scenario.field.threshold
        self.arena_size = scenario.arena_size

    def decide(self, observation: Observation, rng: np.random.Generator) -> Decision:
        exact = exact_partition(
            observation.positions,
            observation.sources,
            self.amplitudes,
            self.decays,
            self.threshold,
            self.arena_size,
        )
        return Decision(cvt_targets(exact.centroids), cells=exact.cells)
