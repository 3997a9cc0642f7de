"""The policy interface: what a robot drives to this tick, from what the network observed.

A policy is one class with one method, :meth:`Policy.decide`, in the shape of the safety layer's
:class:`~masnet_mj.safety.ReferenceFilter` and of mink's ``Task`` and ``Limit``. The loop calls
it once per control tick and never compares policy names; a new policy is a new module and one
:func:`~masnet_mj.policies.register_policy` line. Policies are plain numpy: they import neither
MuJoCo nor Rerun.
"""

from __future__ import annotations

import abc
from collections.abc import Sequence
from typing import TYPE_CHECKING, ClassVar, NamedTuple

import numpy as np

from masnet_mj.network import Knowledge
from masnet_mj.partition import Partition
from masnet_mj.policies.targets import Targets
from masnet_mj.voronoi_ridges import RidgeMemo

if TYPE_CHECKING:
    from masnet_mj.scenario import Scenario

#: No links: shape (0, 2) int.
NO_LINKS = np.zeros((0, 2), dtype=np.intp)
NO_LINKS.flags.writeable = False


class Observation(NamedTuple):
    """What the network knows at the start of a tick. Arrays must not be modified.

    Attributes:
        positions: Robot positions p_i. Shape (n, 2) [m].
        velocities: Robot velocities. Shape (n, 2) [m/s].
        partition: The sensors' cells: assignment, workloads M_i and centroids p_i*.
        sources: Source positions (only baselines that assume a known density may read them).
            Shape (s, 2) [m].
        readings: What each sensor reports this tick, in the order of
            :func:`masnet_mj.layout.sensor_positions`, or None where unknown. Shape (m,).
        links_up: Which robot-robot links work this tick (a ``links_fail`` fault), or None
            when all do. Shape (n, n) bool, symmetric, True on the diagonal.
        ridges: The run's memo of the robots' Voronoi ridges
            (:class:`~masnet_mj.voronoi_ridges.RidgeMemo`), shared by everything that reads
            them this tick; None: compute.
        knowledge: What has reached each robot from the others over a ``[network]``
            (:class:`~masnet_mj.network.Knowledge`: believed positions and workloads, the
            links heard), or None: every robot knows the truth. With a network, ``partition``
            holds each robot's *believed* workload and centroid (from the readings that
            reached it) and ``positions`` the measured ones, each robot's own.
    """

    positions: np.ndarray
    velocities: np.ndarray
    partition: Partition
    sources: np.ndarray
    readings: np.ndarray | None = None
    links_up: np.ndarray | None = None
    ridges: RidgeMemo | None = None
    knowledge: Knowledge | None = None


class Decision(NamedTuple):
    """What a policy decided this tick.

    Attributes:
        targets: Target, gain on kp, mode and leader per robot.
        temporary_links: Robot pairs the policy linked this tick (consensus: Voronoi
            neighbours). Shape (p, 2) int.
        cells: The cells the robots serve as polygons clipped to the arena, if the policy has
            them (else observers compute the Voronoi cells on demand): the exact Voronoi cells,
            or the power cells (``power-equitable``; an empty cell has shape (0, 2)). A list, or
            a sequence that builds them on first access from the policy's own diagram
            (:class:`~masnet_mj.voronoi.LazyCells`). Each shape (k, 2) [m].
        served: The sensors each robot serves, when the policy assigns them itself rather
            than to the nearest robot (``power-equitable``: its power cells), computed from
            the observation's readings. The loop then measures the workloads, H1 and H2 on
            it, since they are the work each robot has. None: the observation's partition.
    """

    targets: Targets
    temporary_links: np.ndarray = NO_LINKS
    cells: Sequence[np.ndarray] | None = None
    served: Partition | None = None


class Policy(abc.ABC):
    """Chooses every robot's target once per control tick.

    Subclasses are built from the scenario (``Policy(scenario)``), keep whatever they need from
    it, and implement :meth:`decide`.

    Attributes:
        uses_graph: Whether the policy uses the eternal communication graph
            (``policy.graph``, ``policy.ba_edges``); the scenario checks those keys only then.
        needs_plumes: Whether the policy integrates the analytic plumes of the sources itself
            (it assumes the density known), so that it cannot follow an evolving gas
            (``gas.model = "neutralization"``); the scenario rejects that pairing.
        reads: The ``policy`` keys the policy reads besides ``algorithm`` (field names:
            ``"encroach_gain"``, ``"graph"``, ...), or None (the default) for every one. A
            sweep's ``--baseline`` of this policy runs once for all values of a grid key it
            does not read (tests/test_policies_registry.py checks each built-in's claim by
            running it with every other key changed).
        eternal_links: The eternal links between robots, if any. Shape (e, 2) int.
        reads_network: Whether the policy decides from what reached each robot (the
            observation's believed partition and ``knowledge``), so that it may run over a
            ``[network]`` that loses, delays or limits anything (the scenario checks).
        placeholder: Whether the policy's targets only stand in for a decision made outside
            (a learning environment's action, ``Simulation.step(targets)``): the safety layer
            then shapes only that decision, and a tick acted on without one holds still.
    """

    uses_graph: ClassVar[bool] = False
    needs_plumes: ClassVar[bool] = False
    placeholder: ClassVar[bool] = False
    reads: ClassVar[frozenset[str] | None] = None
    reads_network: ClassVar[bool] = False

    def __init__(self, scenario: Scenario) -> None:
        self.eternal_links: np.ndarray = NO_LINKS

    def reset(self) -> None:  # noqa: B027 - a hook, deliberately empty by default
        """Forget what earlier runs left behind; called at the start of every run, before its
        first :meth:`decide`. A policy with state across ticks resets it here (and calls this
        from ``__init__``, so that a policy used without a loop starts clean too)."""

    @abc.abstractmethod
    def decide(self, observation: Observation, rng: np.random.Generator) -> Decision:
        """Choose the targets of this tick.

        Args:
            observation: Positions, velocities and the sensors' partition.
            rng: The policy's own random stream (derived from the scenario seed).
        """
