"""The collision row of two sphere-hulled robots, written once, and the pairs a tick measures.

Every solver of the safety layer keeps a pair (a, b) of robots apart with one row on their
displacements dq = v dt over a control period:

    n_ab . (dq_a - dq_b) <= (gain / dt) (gap_ab - min_distance)   if gap_ab < detection distance,

n_ab the unit vector from a's centre to b's, gap_ab the distance between the hull surfaces.
It is mink 1.3's CollisionAvoidanceLimit row for sphere hulls, except within min_distance
(0 <= gap < min_distance), where mink's bound is 0 and this one negative: the pair must part.
Why: the PD law follows a reference r = p + v dt at the steady velocity v (1 + kp g dt / kd),
and g is the policy's gain per robot (the encroach gain differs), so two robots held at zero
relative normal velocity by a bound of 0 drift together at a fraction of their speed, and touch
in a crowd that pushes one along ahead of another (docs/safety.md). Overlapping hulls
(gap < 0) have the bound 0, as mink's.

:class:`RowRule` is the bound; :class:`PairGeometry` the offsets, centre distances and gaps of a
set of pairs, measured once per tick and read by every test and row built from them: the
closed form's check (:mod:`~masnet_mj.safety.closed_form`), the grouped path's
(:mod:`~masnet_mj.safety.grouped`), its group QPs (:mod:`~masnet_mj.safety.group_qp`) and the
split coupling (:mod:`~masnet_mj.safety.split`). The whole-scene QP's rows
(:class:`~masnet_mj.safety.row_limit.HullPairsLimit`) are measured by MuJoCo, as mink's, with
this bound within min_distance; tests/test_safety_rows.py checks the two against each other and
against mink's own limit.

Plain numpy: neither mujoco nor mink is imported here.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from masnet_mj.safety.tuning import Tuning


class RowRule:
    """The bound of a pair's collision row as a function of its gap.

    Args:
        tuning: dt, min_distance, collision_gain and detection_distance are read here.
    """

    def __init__(self, tuning: Tuning) -> None:
        #: gain / dt [1/s], folded once, so that every solver computes a bound with the same two
        #: floating-point operations.
        self.scale = tuning.collision_gain / tuning.dt
        self.min_distance = tuning.min_distance
        self.detection_distance = tuning.detection_distance

    def room(self, gap: np.ndarray) -> np.ndarray:
        """(gain / dt) (gap - min_distance) per pair: the bound of a row whose hulls do not
        overlap, negative within min_distance (the pair must part). Shape (m,) [m] -> (m,)
        [m of dq]."""
        return self.scale * (gap - self.min_distance)

    def bound(self, gap: np.ndarray) -> np.ndarray:
        """The row's bound per pair: :meth:`room`, and 0 for overlapping hulls (gap < 0; mink's
        bound there). Shape (m,) [m] -> (m,) [m of dq]."""
        return np.where(gap >= 0.0, self.room(gap), 0.0)

    def in_range(self, geometry: PairGeometry, slack: float = 0.0) -> np.ndarray:
        """Which pairs have a row: centre distance below the radius sum plus the detection
        distance plus ``slack`` [m] (the closed form's margin against rounding). Shape (m,)
        bool."""
        return geometry.distance < geometry.radius_sum + self.detection_distance + slack


class PairGeometry(NamedTuple):
    """Pairs of robots as one tick measures them.

    Attributes:
        first: First robot of each pair (the row's normal points from it). Shape (m,) int.
        second: Second robot of each pair. Shape (m,) int.
        offset: Second robot's position minus the first's. Shape (m, 2) [m].
        distance: Centre distance, |offset|. Shape (m,) [m].
        radius_sum: The two hull radii's sum. Shape (m,) [m].
        gap: Distance between the hull surfaces, distance minus the radius sum. Shape (m,) [m].
    """

    first: np.ndarray
    second: np.ndarray
    offset: np.ndarray
    distance: np.ndarray
    radius_sum: np.ndarray
    gap: np.ndarray

    @classmethod
    def measure(
        cls, positions: np.ndarray, first: np.ndarray, second: np.ndarray, radius_sum: np.ndarray
    ) -> PairGeometry:
        """Measure the pairs (first[k], second[k]) at ``positions`` (shape (n, 2) [m]), whose
        hull radii sum to ``radius_sum`` (shape (m,) [m])."""
        offset = positions[second] - positions[first]
        distance = np.sqrt(np.einsum("ij,ij->i", offset, offset))
        return cls(first, second, offset, distance, radius_sum, distance - radius_sum)

    @classmethod
    def of_hulls(
        cls, positions: np.ndarray, pairs: np.ndarray, hull_radius: np.ndarray
    ) -> PairGeometry:
        """Measure robot index pairs (shape (m, 2) int) at ``positions`` (shape (n, 2) [m]),
        each robot's sphere hull of radius ``hull_radius`` (shape (n,) [m])."""
        first, second = pairs[:, 0], pairs[:, 1]
        return cls.measure(positions, first, second, hull_radius[first] + hull_radius[second])

    def take(self, index: np.ndarray) -> PairGeometry:
        """The pairs at ``index`` (int, or bool of shape (m,)), measured as before."""
        return PairGeometry(*(array[index] for array in self))

    @property
    def pairs(self) -> np.ndarray:
        """The pairs as rows (first, second). Shape (m, 2) int."""
        return np.column_stack([self.first, self.second])

    def closing(self, step: np.ndarray, floor: float = 0.0) -> np.ndarray:
        """n_ab . (dq_a - dq_b) per pair: how far the displacements ``step`` (shape (n, 2)
        [m]) close the pair along its normal. Shape (m,) [m]. The distance is taken as at
        least ``floor`` [m] (0: coincident centres give NaN or inf, and the callers, which
        treat gap <= 0 as binding, never read them)."""
        relative = step[self.first] - step[self.second]
        distance = np.maximum(self.distance, floor) if floor else self.distance
        return np.einsum("ij,ij->i", self.offset, relative) / distance

    def normals(self) -> np.ndarray:
        """The unit normal n_ab per pair, shape (m, 2); (1, 0) for coincident centres, as
        mju_normalize3 turns mink's zero normal into (1, 0, 0)."""
        distance = self.distance
        if distance.all():
            return self.offset / distance[:, None]
        normal = self.offset / np.where(distance > 0.0, distance, 1.0)[:, None]
        normal[distance == 0.0] = [1.0, 0.0]
        return normal
