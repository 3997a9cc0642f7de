"""A policy learned by imitating Algorithm 1 from what each robot observes (LPAC-style, small).

The model: each robot's step toward its centroid, c_i - p_i [m], as a linear function of its
observation (``masnet_mj.envs.observations``): its local map of readings normalised to sum to
one (the density-weighted mean offset within the map is linear in it), and its neighbours'
relative positions (where its cell is cut off). ``imitate_cvt.py`` fits the weights by least
squares and saves them beside this file; the policy is then usable everywhere a policy is:

    masnet-mj run paper-static-cvt --set policy.algorithm=learned_cvt:LearnedCVT

(from this folder, or with it on PYTHONPATH).
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from masnet_mj import graph
from masnet_mj.envs.observations import ObservationShape, Observer
from masnet_mj.layout import sensor_positions
from masnet_mj.policies import Decision, Observation, Policy, plain_targets
from masnet_mj.scenario import Scenario

#: Where imitate_cvt.py saves the fitted weights and the policy reads them: the environment
#: variable LEARNED_CVT_WEIGHTS, else the file beside this one (the weights of docs/learning.md).
WEIGHTS = Path(os.environ.get("LEARNED_CVT_WEIGHTS", Path(__file__).with_name("learned_cvt.npz")))
#: The observation the model reads: k neighbours, a K x K map a quarter of the arena wide.
NEIGHBOURS, MAP_CELLS = 6, 8


def features(observation: dict[str, np.ndarray]) -> np.ndarray:
    """The model's inputs per robot: normalised map, neighbours' offsets, 1. Shape (n, f)."""
    maps = observation["local_map"].reshape(len(observation["position"]), -1).astype(float)
    mass = maps.sum(axis=1, keepdims=True)
    # An empty map (no reading near the robot) has no mean: it reads as zeros.
    normalised = np.divide(maps, mass, out=np.zeros_like(maps), where=mass > 0)
    neighbours = observation["neighbours"].reshape(len(maps), -1).astype(float)
    return np.hstack([normalised, neighbours, np.ones((len(maps), 1))])


class LearnedCVT(Policy):
    """Every robot steps by the fitted linear model of its own observation."""

    def __init__(self, scenario: Scenario) -> None:
        super().__init__(scenario)
        self.size = scenario.arena_size
        shape = ObservationShape(NEIGHBOURS, MAP_CELLS, map_side=self.size / 4)
        self.observer = Observer(sensor_positions(scenario), self.size, shape)
        # The links the environment's observations hold: the eternal ones, and every tick
        # the robots whose cells border (the observer's, from the partition).
        self.eternal = graph.scenario_links(scenario)
        self.weights = np.load(WEIGHTS)["weights"]  # shape (f, 2)

    def decide(self, observation: Observation, rng: np.random.Generator) -> Decision:
        p = observation.positions
        assert observation.readings is not None  # the loop hands every tick's readings on
        part = observation.partition
        links = np.concatenate([self.eternal, self.observer.bordering(p, part.assignment)])
        seen = self.observer.observe(
            p, observation.velocities, part.masses, observation.readings, links
        )
        targets = np.clip(p + features(seen) @ self.weights, 0.0, self.size)
        return Decision(plain_targets(targets))
