"""The equitable baseline: every robot drives to the centroid of its power cell, whose weights
a dual ascent moves toward equal workloads.

The sensors are split by a power diagram (sensor j to argmin_i |q_j - p_i|^2 - w_i). Each tick
the weights w take at most :data:`EVALUATIONS_PER_TICK` power assignments of dual ascent
(:func:`~masnet_mj.partition.equitable.equalize_weights`), warm-started from the last tick's,
toward workloads within :data:`WORKLOAD_RTOL` of the mean (so the cells are equal only once the
ascent has caught up, not on every tick); each robot then targets its power cell's
density-weighted centroid, a Lloyd step on centroidal power diagrams of equal mass (Cortés
2010; Pavone, Arsie, Frazzoli, Bullo 2011; Bourne and Roper 2015). It is centralised (one
ascent over all the sensors' readings), where consensus only talks to neighbours.

The robots serve their power cells (``Decision.served``, also :attr:`PowerEquitablePolicy.
power_cells`): the run's ``h1``, ``h2`` are measured on them, and the paper's, on the Voronoi
cells of the same positions (eq. 2, 5), are reported beside as ``h1_voronoi``, ``h2_voronoi``
(``docs/metrics.md``). Its near-zero H2 is a property of the partition it draws, not of where
its robots stand: on the Voronoi cells its H2 is about consensus's (0.13-0.24x CVT's per seed), and
equal-workload power cells drawn at CVT's own final positions are as balanced. It is a
baseline for the balance a partition can give, not a policy that beats consensus on eq. 5.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from masnet_mj.field import sensor_readings
from masnet_mj.layout import sensor_positions
from masnet_mj.partition import Partition
from masnet_mj.partition.equitable import equalize_weights
from masnet_mj.partition.power_ridges import PowerCells
from masnet_mj.partition.raster import SensorGrid
from masnet_mj.policies.base import Decision, Observation, Policy
from masnet_mj.policies.targets import cvt_targets
from masnet_mj.voronoi import LazyCells

if TYPE_CHECKING:
    from masnet_mj.scenario import Scenario

#: Power assignments per tick: bounds the policy's cost; warm starts carry the rest over.
EVALUATIONS_PER_TICK = 10
#: Workloads within this fraction of the mean count as equal; the ascent stops there.
WORKLOAD_RTOL = 1e-3
#: The first tick's ascent step [m^2 / (density m^2)]; backtracking adapts it within a tick.
INITIAL_STEP = 1.0


class PowerEquitablePolicy(Policy):
    """``policy.algorithm = "power-equitable"``: Lloyd steps on equal-workload power cells.

    Attributes:
        weights: The power weights of the last tick, mean 0. Shape (n,) [m^2].
        power_cells: The last tick's power partition (its ``masses`` are the workloads the
            policy equalises), or None before the first tick.
    """

    reads = frozenset()  # no other policy key

    def __init__(self, scenario: Scenario) -> None:
        super().__init__(scenario)
        self.n = scenario.robots.count
        self.sensors = sensor_positions(scenario)
        self._grid = SensorGrid.of(self.sensors)  # the power cells read off their ridges
        self.size = scenario.arena_size
        self.cell_area = self.size**2 / len(self.sensors)
        self.amplitudes = np.array(scenario.source_amplitudes())
        self.decays = np.array(scenario.source_decays())
        self.threshold = scenario.field.threshold
        self.weights = np.zeros(self.n)
        self.power_cells: Partition | None = None
        self._step = INITIAL_STEP
        self._sources: np.ndarray | None = None
        self._readings = np.zeros(len(self.sensors))
        self.reset()

    def reset(self) -> None:
        """Start a run from zero weights (the ordinary Voronoi cells) and the first tick's
        step, so that two runs of one Simulation decide alike."""
        self._step, self._sources = INITIAL_STEP, None
        self.weights = np.zeros(self.n)

    def decide(self, observation: Observation, rng: np.random.Generator) -> Decision:
        balance = equalize_weights(
            self.sensors,
            # The sensors' own readings; an observation without them (built by hand) falls
            # back on the noiseless field of the sources.
            observation.readings
            if observation.readings is not None
            else self._readings_for(observation.sources),
            observation.positions,
            self.cell_area,
            self.weights,
            self._step,
            max_evaluations=EVALUATIONS_PER_TICK,
            rtol=WORKLOAD_RTOL,
            grid=self._grid,
        )
        self.weights, self._step, self.power_cells = (
            balance.weights,
            balance.step,
            balance.partition,
        )
        # The robots serve their power cells: the loop measures H1 and H2 on them, and a
        # recording draws their polygons (built only if it does).
        cells = LazyCells(PowerCells(observation.positions, self.weights, self.size))
        return Decision(
            cvt_targets(balance.partition.centroids), cells=cells, served=balance.partition
        )

    def _readings_for(self, sources: np.ndarray) -> np.ndarray:
        """The noiseless readings for the sources, recomputed only when they moved."""
        if self._sources is None or not np.array_equal(sources, self._sources):
            self._sources = sources.copy()
            self._readings = sensor_readings(
                self.sensors, sources, self.amplitudes, self.decays, self.threshold
            )
        return self._readings
