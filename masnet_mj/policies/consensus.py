"""Algorithm 2 (workload consensus): with probability rho_0, drive toward the busiest neighbour.

The neighbours of robot i are the eternal links (a Barabási–Albert graph grown once, or the
complete graph) and this tick's temporary links (robots whose exact Voronoi cells share a
boundary inside the arena).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from masnet_mj import graph
from masnet_mj.policies.base import Decision, Observation, Policy
from masnet_mj.policies.targets import MODE_CVT, MODE_ENCROACH, Targets
from masnet_mj.voronoi import voronoi_neighbours

if TYPE_CHECKING:
    from masnet_mj.scenario import Scenario


class ConsensusPolicy(Policy):
    """``policy.algorithm = "consensus"``: Algorithm 2 over eternal and temporary links."""

    uses_graph = True

    def __init__(self, scenario: Scenario) -> None:
        super().__init__(scenario)
        p = scenario.policy
        self.n = scenario.robots.count
        self.arena_size = scenario.arena_size
        self.encroach_gain = p.encroach_gain
        self.eternal_links = graph.eternal_links(
            self.n, p.graph, p.ba_edges, scenario.resolved_seed(p.graph_seed)
        )

    def decide(self, observation: Observation, rng: np.random.Generator) -> Decision:
        positions = observation.positions
        # The cells are not needed here: observers that draw them compute them on demand.
        temporary_links = voronoi_neighbours(positions, self.arena_size)
        adjacency = graph.adjacency(self.n, self.eternal_links, temporary_links)
        targets = consensus_targets(
            positions,
            observation.partition.centroids,
            observation.partition.masses,
            adjacency,
            rng,
            self.encroach_gain,
        )
        return Decision(targets, temporary_links=temporary_links)


def encroach_threshold(own: np.ndarray, busiest: np.ndarray) -> np.ndarray:
    """rho_0 = |M_m - M_i| / M_i (eq. 9), clamped to [0, 1].

    Args:
        own: M_i. Shape (n,).
        busiest: M_m, the largest workload among i's neighbours (i included). Shape (n,).

    Returns:
        rho_0. Shape (n,).
    """
    gap = np.abs(busiest - own)
    # M_i = 0 makes eq. 9 infinite: an idle robot with a busier neighbour always encroaches
    # (rho_0 = 1). With no gap at all (an idle robot among idle neighbours) there is nothing to
    # balance, so rho_0 = 0 and it follows CVT.
    ratio = np.divide(gap, own, out=np.ones_like(gap), where=own > 0.0)
    return np.where(gap > 0.0, np.clip(ratio, 0.0, 1.0), 0.0)


def consensus_targets(
    robots: np.ndarray,
    centroids: np.ndarray,
    masses: np.ndarray,
    adjacency: np.ndarray,
    rng: np.random.Generator,
    encroach_gain: float,
) -> Targets:
    """Algorithm 2: with probability rho_0, drive gently toward the busiest neighbour.

    Args:
        robots: p_i. Shape (n, 2) [m].
        centroids: p_i*. Shape (n, 2) [m].
        masses: M_i. Shape (n,).
        adjacency: Links, a_ii = 1. Shape (n, n) bool.
        rng: Draws rho^i ~ U(0, 1), one per robot per tick whatever the outcome, so the random
            stream does not depend on the branch taken.
        encroach_gain: Factor < 1 on kp toward p_m ("the encroach movement cannot be too fast").
    """
    n = len(robots)
    # Busiest neighbour: argmax over N_i; argmax takes the lowest index on ties.
    neighbour_mass = np.where(adjacency, masses[None, :], -np.inf)
    leaders = np.argmax(neighbour_mass, axis=1)
    rho0 = encroach_threshold(masses, masses[leaders])
    rho = rng.uniform(size=n)
    encroach = (rho <= rho0) & (leaders != np.arange(n))
    positions = np.where(encroach[:, None], robots[leaders], centroids)
    return Targets(
        positions=positions,
        gains=np.where(encroach, encroach_gain, 1.0),
        modes=np.where(encroach, MODE_ENCROACH, MODE_CVT),
        leaders=np.where(encroach, leaders, np.arange(n)),
    )
