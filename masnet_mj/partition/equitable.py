"""Power weights that give every robot the same workload: semi-discrete optimal transport.

Sensor j carries the mass nu_j = phi(q_j) Delta A; each of the n robots should receive the
same share mu = sum_j nu_j / n. The power diagram with weights w (sensor j to
argmin_i |q_j - p_i|^2 - w_i, :mod:`~masnet_mj.partition.power`) solves this transport problem
when w maximises the concave dual (Aurenhammer, Hoffmann, Aronov 1998; Mérigot 2011)

    g(w) = sum_j nu_j min_i (|q_j - p_i|^2 - w_i) + mu sum_i w_i,

whose (super)gradient is dg/dw_i = mu - M_i(w): a robot whose cell is too light has its weight
raised. :func:`equalize_weights` is gradient ascent on g with an Armijo backtracking step that
grows again after every accepted step, warm-started from the last call's weights and step,
with a bounded number of evaluations per call. On discrete sensors M_i(w) is piecewise
constant, so workloads can be equal only to within about one sensor's mass. Plain numpy.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from masnet_mj.partition.cells import Partition, partition
from masnet_mj.partition.power import power_assignment
from masnet_mj.partition.raster import SensorGrid

# Armijo's sufficient-increase fraction, and the step's growth after an accepted step and
# shrink after a rejected one.
_ARMIJO = 0.5
_GROW, _SHRINK = 1.5, 0.5
# The step never leaves this range [m^2 per unit of mass], so it can always recover.
_STEP_RANGE = (1e-9, 1e3)


class Balance(NamedTuple):
    """The result of :func:`equalize_weights`.

    Attributes:
        weights: The power weights w, mean 0. Shape (n,) [m^2].
        step: The ascent step to start from next time [m^2 / (density m^2)].
        partition: The power cells for ``weights``: assignment, workloads, centroids.
        evaluations: Power assignments computed.
    """

    weights: np.ndarray
    step: float
    partition: Partition
    evaluations: int


def equalize_weights(
    sensors: np.ndarray,
    readings: np.ndarray,
    robots: np.ndarray,
    cell_area: float,
    weights: np.ndarray,
    step: float,
    max_evaluations: int = 10,
    rtol: float = 1e-3,
    grid: SensorGrid | None = None,
) -> Balance:
    """Dual ascent on the power weights until every workload is within ``rtol`` of the mean.

    Args:
        sensors: q_j. Shape (m, 2) [m].
        readings: phi(q_j). Shape (m,) [density].
        robots: p_i. Shape (n, 2) [m].
        cell_area: Delta A [m^2].
        weights: Where to start (the last tick's weights). Shape (n,) [m^2].
        step: Where the ascent step starts (the last call's) [m^2 / (density m^2)].
        max_evaluations: Bound on the power assignments computed (at least 1).
        rtol: Stop when max_i |M_i - mu| <= rtol mu.
        grid: The grid the sensors lie on, or None (the power cells read off the diagram's
            ridges then, :func:`~masnet_mj.partition.power.power_assignment`).
    """
    w = np.asarray(weights, dtype=float) - np.mean(weights)
    cells, value = _dual(sensors, readings, robots, cell_area, w, grid)
    target = float(cells.masses.sum()) / len(robots)
    evaluations = 1
    # Total mass 0 (no gas above the threshold): every workload is already equal (0) and the
    # dual is flat; keep the weights.
    while target > 0.0 and evaluations < max_evaluations:
        gradient = target - cells.masses
        if np.max(np.abs(gradient)) <= rtol * target:
            break
        # The gradient sums to 0 (the cells share all the mass), so the trial keeps mean 0; an
        # empty cell (M_i = 0) has the largest gradient mu and its weight rises fastest.
        trial = w + step * gradient
        trial_cells, trial_value = _dual(sensors, readings, robots, cell_area, trial, grid)
        evaluations += 1
        if trial_value >= value + _ARMIJO * step * float(gradient @ gradient):
            w, cells, value = trial, trial_cells, trial_value
            step = min(step * _GROW, _STEP_RANGE[1])
        else:
            step = max(step * _SHRINK, _STEP_RANGE[0])
    # The centroids of the cells kept only: the trials need their workloads alone.
    part = partition(sensors, readings, robots, cell_area, assignment=cells.assignment)
    return Balance(weights=w, step=step, partition=part, evaluations=evaluations)


class _Cells(NamedTuple):
    """A trial's power cells: robot per sensor, shape (m,) int, and workloads, shape (n,)."""

    assignment: np.ndarray
    masses: np.ndarray


def _dual(
    sensors: np.ndarray,
    readings: np.ndarray,
    robots: np.ndarray,
    cell_area: float,
    weights: np.ndarray,
    grid: SensorGrid | None,
) -> tuple[_Cells, float]:
    """The power cells for ``weights`` (workloads as :func:`partition` sums them) and the
    dual g(w)."""
    assignment, cost = power_assignment(sensors, robots, weights, grid)
    masses = np.bincount(assignment, weights=readings, minlength=len(robots)) * cell_area
    target = masses.sum() / len(robots)
    value = float(readings @ cost) * cell_area + float(target * weights.sum())
    return _Cells(assignment, masses), value
