"""The whole-scene QP's collision rows as one :class:`mink.Limit`, measured only where a pair is
in reach.

mink's :class:`mink.CollisionAvoidanceLimit` holds one candidate per pair of hulls (n (n - 1) / 2
of them, seconds to build at 1000 robots), writes a row for each with an infinite bound where
the pair is out of range, and keeps the same bound (0) for a pair inside the minimum distance
as for one at it. :class:`HullPairsLimit` finds the candidates in reach with a KD-tree over the
hull centres each call, measures each with ``mj_geomDistance`` as mink does, and writes only
the rows in range, with mink 1.3's arithmetic (tests/test_safety_rows.py checks them against
mink's own limit, bit for bit) and the one change of :mod:`~masnet_mj.safety.rows`: a pair inside
the minimum distance must part. Only MuJoCo's and mink's public API are used (``mink.Limit`` is
mink's extension point).
"""

from __future__ import annotations

import mink
import mujoco
import numpy as np

from masnet_mj.safety.groups import pairs_within
from masnet_mj.safety.rows import RowRule
from masnet_mj.safety.tuning import Tuning


class HullPairsLimit(mink.Limit):
    """One row per pair of robot hulls closer than the detection distance, none for a removed
    robot's pairs.

    For hulls a, b at distance d (``mj_geomDistance``, capped at the detection distance) with
    witness points x_a, x_b and unit normal n = (x_b - x_a) / |x_b - x_a|, the row is
    s n^T (J_b(x_b) - J_a(x_a)) dq <= bound, s = -1 (+1 for overlapping hulls, where MuJoCo's
    normal flips), bound = gain (d - min_distance) / dt outside the minimum distance, the
    :class:`~masnet_mj.safety.rows.RowRule` room inside it, 0 for overlapping hulls.

    Args:
        model: The compiled scene.
        hull_geoms: Collision geom id of each robot's hull, in robot order. Shape (n,) int.
        tuning: The rows' gains.
    """

    def __init__(self, model: mujoco.MjModel, hull_geoms: np.ndarray, tuning: Tuning) -> None:
        self.model = model
        self.hulls = np.asarray(hull_geoms, dtype=np.intp)
        self.bodies = model.geom_bodyid[self.hulls]
        self.gain = tuning.collision_gain
        self.min_distance = tuning.min_distance
        self.detection_distance = tuning.detection_distance
        self.rule = RowRule(tuning)
        #: Centre distance [m] within which two hulls may be in range: their bounding spheres
        #: plus the detection distance (with room for rounding); farther pairs are not measured.
        self.reach = float(2 * model.geom_rbound[self.hulls].max() + tuning.detection_distance)
        self.reach *= 1.0 + 1e-9
        #: Robots removed from the scene (a fault): their pairs have no rows. Shape (n,) bool.
        self.removed = np.zeros(len(self.hulls), dtype=bool)
        self._fromto = np.empty(6)
        self._normal = np.empty(3)
        self._jac_a = np.empty((3, model.nv))
        self._jac_b = np.empty((3, model.nv))

    def candidates(self, data: mujoco.MjData) -> np.ndarray:
        """Robot pairs (i < j) whose hull centres are within reach, sorted, none with a removed
        robot. Shape (m, 2) int."""
        pairs = pairs_within(data.geom_xpos[self.hulls], self.reach)
        if self.removed.any():
            pairs = pairs[~self.removed[pairs].any(axis=1)]
        return pairs

    def compute_qp_inequalities(
        self, configuration: mink.Configuration, dt: float
    ) -> mink.Constraint:
        model, data = self.model, configuration.data
        rows: list[np.ndarray] = []
        bounds: list[float] = []
        for i, j in self.candidates(data):
            # mink's pair order, lower geom id first: the normal points from it.
            a, b = (i, j) if self.hulls[i] < self.hulls[j] else (j, i)
            distance = mujoco.mj_geomDistance(
                model,
                data,
                int(self.hulls[a]),
                int(self.hulls[b]),
                self.detection_distance,
                self._fromto,
            )
            if abs(distance - self.detection_distance) < 1e-12:  # out of range (mink's test)
                continue
            rows.append(self._row(data, a, b) * (-1.0 if distance >= 0 else 1.0))
            bounds.append(self._bound(distance, dt))
        if not rows:
            return mink.Constraint()
        return mink.Constraint(G=np.array(rows), h=np.array(bounds))

    def _row(self, data: mujoco.MjData, a: int, b: int) -> np.ndarray:
        """n^T (J_b(x_b) - J_a(x_a)) at the last measured witness points: mink 1.3's
        ``compute_contact_normal_jacobian``, the same operations. Shape (nv,)."""
        fromto, normal = self._fromto, self._normal
        normal[:] = fromto[3:] - fromto[:3]
        mujoco.mju_normalize3(normal)
        mujoco.mj_jac(self.model, data, self._jac_b, None, fromto[3:], self.bodies[b])
        mujoco.mj_jac(self.model, data, self._jac_a, None, fromto[:3], self.bodies[a])
        return normal @ (self._jac_b - self._jac_a)

    def _bound(self, distance: float, dt: float) -> float:
        """The row's bound [m of dq] at hull distance ``distance`` [m]."""
        if distance > self.min_distance:
            return self.gain * (distance - self.min_distance) / dt  # mink 1.3's
        if distance >= 0.0:  # inside the minimum distance: the pair must part
            return float(self.rule.room(np.array([distance]))[0])
        return 0.0  # overlapping hulls: mink's
