"""Algorithm 2 (workload consensus): with probability rho_0, drive toward the busiest neighbour.

The neighbours of robot i are the eternal links (a Barabási–Albert graph grown once, or the
complete graph) and this tick's temporary links (robots whose exact Voronoi cells share a
boundary inside the arena).

Opt-in keys let the consensus settle, as the paper says it does once the workloads are
averaged ("terminated or suppressed"); all default to the paper's rule. ``policy.settle_tolerance``
sets rho_0 = 0 when the relative gap |M_m - M_i| / M_i is below it; ``policy.decision_period``
makes the choice of mode and leader once per period, robots tracking their chosen target (own
centroid or the leader's position, both as they move) in between; ``policy.target_smoothing``
tracks a gain-weighted moving average of the targets (:mod:`~masnet_mj.policies.smoothing`),
which keeps the rule's mean force and averages out its tick-to-tick switching;
``policy.encroach = "expected"`` drives every tick with that mean force itself
(:func:`expected_targets`); ``policy.hold_distance`` holds a robot still while its target is
that close (:mod:`~masnet_mj.policies.hold`). The last two together end with every robot still
(``docs/consensus.md``). One rho is
drawn per robot per tick whatever the settings, so the random stream does not depend on them.
See ``docs/consensus.md`` for what each setting measures.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from masnet_mj import graph
from masnet_mj.network import Knowledge
from masnet_mj.policies.base import Decision, Observation, Policy
from masnet_mj.policies.hold import TargetHold
from masnet_mj.policies.smoothing import TargetSmoother
from masnet_mj.policies.targets import MODE_CVT, MODE_ENCROACH, Targets
from masnet_mj.schedule import tick_of
from masnet_mj.voronoi import LazyCells, VoronoiDiagram

if TYPE_CHECKING:
    from masnet_mj.scenario import Scenario


class ConsensusPolicy(Policy):
    """``policy.algorithm = "consensus"``: Algorithm 2 over eternal and temporary links."""

    uses_graph = True
    reads_network = True

    def __init__(self, scenario: Scenario) -> None:
        super().__init__(scenario)
        p = scenario.policy
        self.n = scenario.robots.count
        self.arena_size = scenario.arena_size
        self.encroach_gain = p.encroach_gain
        self.eternal_links = graph.scenario_links(scenario)
        self.settle_tolerance = p.settle_tolerance
        # Control ticks per decision (the scenario checks the period is a whole number of them).
        self.ticks_per_decision = max(1, tick_of(p.decision_period, scenario.control.rate))
        self.smoother = TargetSmoother(p.target_smoothing, 1.0 / scenario.control.rate)
        self.rule = p.encroach
        self.hold = TargetHold(p.hold_distance)
        self._tick = 0  # ticks decided so far this run
        self._last: Targets | None = None
        self.reset()

    def reset(self) -> None:
        """Start a run: no ticks decided, no last choice, nothing smoothed or held."""
        self._tick, self._last = 0, None
        self.smoother.reset()
        self.hold.reset()

    def decide(self, observation: Observation, rng: np.random.Generator) -> Decision:
        positions = observation.positions
        # One diagram for the links and, built only if an observer reads them, the cells; its
        # ridges are the tracker's of this tick when the run's memo is passed on.
        known = observation.knowledge
        cells: LazyCells | None = None
        if known is None:
            diagram = VoronoiDiagram(positions, self.arena_size, memo=observation.ridges)
            temporary_links, cells = diagram.neighbours, diagram.lazy_cells()
        else:
            # Over a network the links are those that carried news (within range, up, heard),
            # read off the network's own diagram of this tick; the observers' cells are then
            # the loop's, built only if one reads them: no second diagram per tick.
            temporary_links = known.temporary_links
        centroids = observation.partition.centroids
        tick, self._tick = self._tick, self._tick + 1
        if self._last is None or tick % self.ticks_per_decision == 0:
            if known is None:
                adjacency = graph.adjacency(self.n, self.eternal_links, temporary_links)
                if observation.links_up is not None:  # links that failed carry nothing
                    adjacency &= observation.links_up
            else:
                adjacency = known.adjacency  # the links up already, and only those heard
            targets = consensus_targets(
                positions,
                centroids,
                observation.partition.masses,
                adjacency,
                rng,
                self.encroach_gain,
                self.settle_tolerance,
                self.rule,
                known,
            )
            self._last = targets
        else:
            rng.uniform(size=self.n)  # the tick's draws, unused: the stream stays the same
            targets = _keep_choice(self._last, positions, centroids, known)
        targets = self.hold.hold(self.smoother.smooth(targets), positions)
        return Decision(targets, temporary_links=temporary_links, cells=cells)


def _keep_choice(
    last: Targets, robots: np.ndarray, centroids: np.ndarray, known: Knowledge | None = None
) -> Targets:
    """The last decision's modes and leaders, aimed at where the targets are now (believed
    to be, over a network)."""
    encroach = last.modes == MODE_ENCROACH
    positions = np.where(
        encroach[:, None], _leader_positions(robots, last.leaders, known), centroids
    )
    return last._replace(positions=positions)


def _leader_positions(
    robots: np.ndarray, leaders: np.ndarray, known: Knowledge | None
) -> np.ndarray:
    """p_m per robot: its leader's true position, or the one it last heard of. Shape (n, 2)."""
    return robots[leaders] if known is None else known.leader_positions(leaders)


def encroach_threshold(
    own: np.ndarray, busiest: np.ndarray, settle_tolerance: float = 0.0
) -> np.ndarray:
    """rho_0 = |M_m - M_i| / M_i (eq. 9), clamped to [0, 1]; 0 below the settle tolerance.

    Args:
        own: M_i. Shape (n,).
        busiest: M_m, the largest workload among i's neighbours (i included). Shape (n,).
        settle_tolerance: Relative gaps below this count as balanced (rho_0 = 0); 0 is the
            paper's rule.

    Returns:
        rho_0. Shape (n,).
    """
    gap = np.abs(busiest - own)
    # M_i = 0 makes eq. 9 infinite: an idle robot with a busier neighbour always encroaches
    # (rho_0 = 1). With no gap at all (an idle robot among idle neighbours) there is nothing to
    # balance, so rho_0 = 0 and it follows CVT.
    ratio = np.divide(gap, own, out=np.ones_like(gap), where=own > 0.0)
    # With tolerance 0 the comparison is never true (ratio >= 0): the paper's rule, bit for bit.
    settled = ratio < settle_tolerance
    return np.where((gap > 0.0) & ~settled, np.clip(ratio, 0.0, 1.0), 0.0)


def consensus_targets(
    robots: np.ndarray,
    centroids: np.ndarray,
    masses: np.ndarray,
    adjacency: np.ndarray,
    rng: np.random.Generator,
    encroach_gain: float,
    settle_tolerance: float = 0.0,
    rule: str = "random",
    known: Knowledge | None = None,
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
        settle_tolerance: See :func:`encroach_threshold`.
        rule: ``"random"``, the paper's rule: encroach when rho^i <= rho_0. ``"expected"``: the
            force that rule gives on average, every tick (:func:`expected_targets`).
        known: Over a network, what each robot holds of the others: robot i compares its own
            believed M_i (``masses``) with the workloads it last heard from its neighbours and
            drives toward where it last heard its leader was. None: the truth.
    """
    n = len(robots)
    # Busiest neighbour: argmax over N_i; argmax takes the lowest index on ties.
    if known is None:
        neighbour_mass = np.where(adjacency, masses[None, :], -np.inf)
        leaders = np.argmax(neighbour_mass, axis=1)
        busiest = masses[leaders]
    else:
        # Row i is robot i's own view; its diagonal is its own believed workload.
        leaders = np.argmax(np.where(adjacency, known.workloads, -np.inf), axis=1)
        busiest = known.leader_workloads(leaders)
    rho0 = encroach_threshold(masses, busiest, settle_tolerance)
    rho = rng.uniform(size=n)
    leader_positions = _leader_positions(robots, leaders, known)
    if rule == "expected":
        return expected_targets(robots, centroids, leaders, rho0, encroach_gain, leader_positions)
    encroach = (rho <= rho0) & (leaders != np.arange(n))
    positions = np.where(encroach[:, None], leader_positions, centroids)
    return Targets(
        positions=positions,
        gains=np.where(encroach, encroach_gain, 1.0),
        modes=np.where(encroach, MODE_ENCROACH, MODE_CVT),
        leaders=np.where(encroach, leaders, np.arange(n)),
    )


def expected_targets(
    robots: np.ndarray,
    centroids: np.ndarray,
    leaders: np.ndarray,
    rho0: np.ndarray,
    encroach_gain: float,
    leader_positions: np.ndarray | None = None,
) -> Targets:
    """The paper's random choice replaced by its mean force, so that the targets stop switching.

    Under the paper's rule the PD force toward the target (eq. 8) is kp (p* - p) with
    probability 1 - rho_0 and kp g (p_m - p) with probability rho_0. Its mean,
    kp [(1 - rho_0)(p* - p) + rho_0 g (p_m - p)], is the force toward the target
    [(1 - rho_0) p* + rho_0 g p_m] / (1 - rho_0 + rho_0 g) at gain 1 - rho_0 + rho_0 g, which
    is what this returns. The gain is at least min(1, g) > 0, so the division is safe. A robot
    is in MODE_ENCROACH when its leader pulls it at all (rho_0 > 0).

    Args:
        robots: p_i. Shape (n, 2) [m].
        centroids: p_i*. Shape (n, 2) [m].
        leaders: m, the busiest neighbour (i itself when i is the busiest). Shape (n,) int.
        rho0: Encroach thresholds, in [0, 1]. Shape (n,).
        encroach_gain: g, the factor on kp toward p_m.
        leader_positions: p_m per robot (where each believes its leader is, over a network);
            None: ``robots[leaders]``. Shape (n, 2) [m].
    """
    own = np.arange(len(robots))
    if leader_positions is None:
        leader_positions = robots[leaders]
    # A robot that is its own leader has nobody to move toward (the random rule's
    # ``leaders != i`` guard): all its weight goes to its centroid.
    rho0 = np.where(leaders != own, rho0, 0.0)
    cvt_weight, encroach_weight = 1.0 - rho0, rho0 * encroach_gain
    gains = cvt_weight + encroach_weight
    positions = (
        cvt_weight[:, None] * centroids + encroach_weight[:, None] * leader_positions
    ) / gains[:, None]
    pulled = rho0 > 0.0
    return Targets(
        positions=positions,
        gains=gains,
        modes=np.where(pulled, MODE_ENCROACH, MODE_CVT),
        leaders=np.where(pulled, leaders, own),
    )
