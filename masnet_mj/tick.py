"""What observers see: a static description of the run, and one state per control tick.

Observers (the recorder, benchmarks, tests) read only :class:`RunInfo` and :class:`TickState`,
never the simulation's own attributes; they must not modify the arrays.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from dataclasses import field as dataclass_field
from functools import cached_property
from typing import TYPE_CHECKING, Any, NamedTuple, Protocol

import numpy as np

from masnet_mj.field import density
from masnet_mj.partition import Partition
from masnet_mj.policies.targets import MODE_ENCROACH, Targets
from masnet_mj.voronoi import VoronoiDiagram
from masnet_mj.voronoi_ridges import RidgeMemo

if TYPE_CHECKING:
    from masnet_mj.safety import Reference
    from masnet_mj.scenario import Scenario


@dataclass(frozen=True, eq=False)
class RunInfo:
    """What does not change during a run.

    Attributes:
        scenario: The scenario that runs.
        sensors: Sensor positions q_j. Shape (m, 2) [m].
        eternal_links: The policy's eternal links (empty if it has none). Shape (e, 2) int.
        hull_radius: Robot hull radius [m].
    """

    scenario: Scenario
    sensors: np.ndarray
    eternal_links: np.ndarray
    hull_radius: float

    @property
    def n_robots(self) -> int:
        return self.scenario.robots.count

    @property
    def arena_size(self) -> float:
        """Side of the square arena [m]."""
        return self.scenario.arena_size


class DensitySample(Protocol):
    """The gas density as it stands, for observers that draw it (:class:`FieldSnapshot`, or an
    evolving model's grid)."""

    @property
    def sources(self) -> np.ndarray:
        """Source positions. Shape (s, 2) [m]."""
        ...

    def sample(self, points: np.ndarray) -> np.ndarray:
        """phi at points, before the sensors' threshold. Shape (k, 2) [m] -> (k,) [density]."""
        ...


class Meter(Protocol):
    """An observer that sums a run up: called with every tick's state, then asked once."""

    def __call__(self, state: TickState) -> None: ...

    def summary(self) -> dict[str, Any]:
        """Figures of the whole run, merged into ``summary.json``."""
        ...


class FieldSnapshot(NamedTuple):
    """The gas density phi as it stands, for observers that draw it.

    Attributes:
        sources: Plume centres mu_j. Shape (s, 2) [m].
        amplitudes: A_j. Shape (s,) [density].
        decays: k_j. Shape (s,) [1/m^2].
    """

    sources: np.ndarray
    amplitudes: np.ndarray
    decays: np.ndarray

    def sample(self, points: np.ndarray) -> np.ndarray:
        """phi at points, before the sensors' threshold. Shape (k, 2) [m] -> (k,) [density]."""
        return density(points, self.sources, self.amplitudes, self.decays)


@dataclass(frozen=True, eq=False)
class TickState:
    """Everything one tick measured and decided. Arrays must not be modified.

    Attributes:
        tick: Control tick index.
        time: Simulated time at the start of the tick [s].
        final: True for the last state of a run (its decision is not acted on).
        positions: Robot positions p_i. Shape (n, 2) [m].
        velocities: Robot velocities. Shape (n, 2) [m/s].
        sources: Source positions. Shape (s, 2) [m].
        readings: Sensor readings. Shape (m,) [density].
        partition: Assignment, workloads and centroids.
        targets: The policy's targets, gains, modes and leaders.
        reference: What the PD law tracks: positions and velocities, each shape (n, 2).
        temporary_links: Robot pairs the policy linked this tick. Shape (p, 2) int.
        h1: Information uncertainty H1 [density m^4].
        h2: Workload imbalance H2 [(density m^2)^2].
        mean_centroid_distance: Mean |p_i* - p_i| [m].
        min_pair_distance: Smallest centre distance between two robots [m] (inf for one).
        robot_contacts: Robot-robot contacts summed over all physics steps so far.
        field: The density, on the first tick and whenever it changed since the last; else
            None.
        policy_cells: The cells the policy computed (:attr:`Decision.cells`); read
            :attr:`cells`.
        ridges: The run's memo of the robots' Voronoi ridges
            (:class:`~masnet_mj.voronoi_ridges.RidgeMemo`), which :attr:`cells` reads when the
            policy has none of its own; None: compute.
    """

    tick: int
    time: float
    final: bool
    positions: np.ndarray
    velocities: np.ndarray
    sources: np.ndarray
    readings: np.ndarray
    partition: Partition
    targets: Targets
    reference: Reference
    temporary_links: np.ndarray
    h1: float
    h2: float
    mean_centroid_distance: float
    min_pair_distance: float
    robot_contacts: int
    field: DensitySample | None
    arena_size: float
    policy_cells: Sequence[np.ndarray] | None = None
    #: Further per-tick figures by name (the field model's, the faults'), e.g. ``gas_remaining``.
    extra: dict[str, float] = dataclass_field(default_factory=dict)
    #: Which robots work (a ``robot_fails`` fault stops one), or None when all do. Shape (n,).
    working: np.ndarray | None = None
    ridges: RidgeMemo | None = None

    def __init__(
        self,
        tick: int,
        time: float,
        final: bool,
        positions: np.ndarray,
        velocities: np.ndarray,
        sources: np.ndarray,
        readings: np.ndarray,
        partition: Partition,
        targets: Targets,
        reference: Reference,
        temporary_links: np.ndarray,
        h1: float,
        h2: float,
        mean_centroid_distance: float,
        min_pair_distance: float,
        robot_contacts: int,
        field: DensitySample | None,
        arena_size: float,
        policy_cells: Sequence[np.ndarray] | None = None,
        extra: dict[str, float] | None = None,
        working: np.ndarray | None = None,
        ridges: RidgeMemo | None = None,
    ) -> None:
        # The dataclass's own __init__ (which dataclass keeps this one in place of) sets the
        # 22 fields one frozen-bypassing __setattr__ at a time; one dict update, every tick, is
        # the same instance at a third of the cost. extra=None is the default_factory's {}.
        self.__dict__.update(
            tick=tick,
            time=time,
            final=final,
            positions=positions,
            velocities=velocities,
            sources=sources,
            readings=readings,
            partition=partition,
            targets=targets,
            reference=reference,
            temporary_links=temporary_links,
            h1=h1,
            h2=h2,
            mean_centroid_distance=mean_centroid_distance,
            min_pair_distance=min_pair_distance,
            robot_contacts=robot_contacts,
            field=field,
            arena_size=arena_size,
            policy_cells=policy_cells,
            extra={} if extra is None else extra,
            working=working,
            ridges=ridges,
        )

    @cached_property
    def cells(self) -> list[np.ndarray] | None:
        """The cells the robots serve, clipped to the arena, each shape (k, 2) [m]: the exact
        Voronoi cells, or a policy's own (``power-equitable``: its power cells, an empty one
        shape (0, 2)).

        The policy's own when it has them (built now from its diagram if it handed on
        :class:`~masnet_mj.voronoi.LazyCells`: one qhull call per tick), else computed on first
        access (:attr:`~masnet_mj.voronoi.VoronoiDiagram.cells`: up to 50 robots
        :func:`~masnet_mj.voronoi.bounded_voronoi`'s to the bit, above it cut from the arena);
        None if qhull fails on the positions.
        """
        if self.policy_cells is not None:
            return list(self.policy_cells)
        try:
            return VoronoiDiagram(self.positions, self.arena_size, memo=self.ridges).cells
        except ValueError:
            return None

    def with_decision(self, targets: Targets, reference: Reference) -> TickState:
        """The same tick decided otherwise: these targets and reference, every measurement
        kept (``dataclasses.replace`` would do it, at several times the cost)."""
        state = object.__new__(TickState)
        state.__dict__.update(self.__dict__, targets=targets, reference=reference)
        return state

    @property
    def encroaching(self) -> int:
        """Robots encroaching on a busier neighbour this tick."""
        return int(np.count_nonzero(self.targets.modes == MODE_ENCROACH))
