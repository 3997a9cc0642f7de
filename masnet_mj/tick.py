"""What observers see: a static description of the run, and one state per control tick.

Observers (the recorder, benchmarks, tests) read only :class:`RunInfo` and :class:`TickState`,
never the simulation's own attributes; they must not modify the arrays.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from dataclasses import field as dataclass_field
from functools import cached_property
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np

from masnet_mj.policies.targets import MODE_ENCROACH, Targets

if TYPE_CHECKING:  # annotations only: the tick's state reaches no geometry at run time
    from masnet_mj.partition import Partition
    from masnet_mj.safety import Reference
    from masnet_mj.scenario import Scenario
    from masnet_mj.voronoi_ridges import RidgeMemo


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
        policy_cells: The cells the robots serve, as the loop hands them on: the policy's own
            (:attr:`Decision.cells`) or the exact Voronoi cells, built when first read
            (:class:`~masnet_mj.voronoi.DeferredCells`); read :attr:`cells`. None: none.
        ridges: The run's memo of the robots' Voronoi ridges
            (:class:`~masnet_mj.voronoi_ridges.RidgeMemo`), shared by the tick's readers of
            the same positions; None: none.
        believed: Over a ``[network]`` that is not perfect, the partition the robots acted on:
            each one's believed workload M_i and centroid (from the readings that reached it);
            None without one (``partition`` is always the true one).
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
    believed: Partition | None = None

    @cached_property
    def cells(self) -> list[np.ndarray] | None:
        """The cells the robots serve, clipped to the arena, each shape (k, 2) [m]: the exact
        Voronoi cells, or a policy's own (``power-equitable``: its power cells, an empty one
        shape (0, 2)).

        Built on first access from :attr:`policy_cells` (one qhull call per tick where they are
        deferred: :attr:`~masnet_mj.voronoi.VoronoiDiagram.cells`, up to 50 robots
        :func:`~masnet_mj.voronoi.bounded_voronoi`'s to the bit, above it cut from the arena);
        None if there are none, or qhull fails on the positions.
        """
        if self.policy_cells is None:
            return None
        try:
            return list(self.policy_cells)
        except ValueError:  # qhull failed (coincident robots): no cells to show
            return None

    def read_only(self) -> TickState:
        """The same state with every array (its own, and those of its partition, targets and
        reference) a read-only view: what observers are handed, so that one cannot change what
        the run and the other observers see. The run's own arrays stay as they are."""
        state = object.__new__(TickState)
        state.__dict__.update({k: _read_only(v) for k, v in self.__dict__.items()})
        return state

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


def _read_only(value: Any) -> Any:
    """A read-only view of an array, a named tuple of read-only views for a named tuple (the
    partition, the targets, the reference); anything else as it is."""
    if isinstance(value, np.ndarray):
        view = value.view()
        view.flags.writeable = False
        return view
    if isinstance(value, tuple) and hasattr(value, "_fields"):
        return type(value)(*(_read_only(item) for item in value))
    return value
