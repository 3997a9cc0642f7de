"""mink's differential-IK QP over one group of slide-joint robots, built in numpy and handed to
daqp directly.

The same QP as :class:`~masnet_mj.safety.ik_problem.IkProblem` over a scene of just the group's
robots (tests/test_group_qp.py compares the two on random groups), without mink's per-task and
per-pair Python set-up: for robots on two slide joints each, mink 1.3 builds

    min_dq  dq^T H dq / 2 + c^T dq,   H = diag(w + damping),   c = -w alpha (target - site),
    s.t.    max(-v_max dt, -g_c (q - lower)) <= dq <= min(v_max dt, g_c (upper - q)),
            n_ab . (dq_a - dq_b) <= g_p (gap_ab - min_distance) / dt   per pair in range,

over the displacement dq = v dt: FrameTask weights w = cost^2 on each robot's own two dofs
(the centre site's translation Jacobian is the identity there), solve_ik's Levenberg-Marquardt
``damping`` on the diagonal, VelocityLimit and ConfigurationLimit (gain g_c) as bounds, and one
CollisionAvoidanceLimit row (gain g_p) per pair of sphere hulls whose gap is below the detection
distance, n_ab the unit vector from hull a's centre to hull b's (the sign mink gives both the
separated and the overlapping case). mink writes the two box limits as four general rows; daqp
takes them here as simple bounds, which is the same feasible set. The optimum is unique (H is
positive definite), so the two formulations give the same dq up to rounding.

Groups of more than :data:`SPARSE_ABOVE` robots (a packed crowd pressing on itself makes one
of hundreds) are solved sparsely instead, by :func:`~masnet_mj.safety.sparse_qp.solve_sparse`.

Plain numpy, scipy, daqp and piqp: neither mujoco nor mink is imported here.
"""

from __future__ import annotations

import daqp
import numpy as np
import scipy.sparse as sp

from masnet_mj.accelerators import SPARSE_GROUP_ABOVE as SPARSE_ABOVE
from masnet_mj.exceptions import MasnetError
from masnet_mj.safety.rows import PairGeometry, RowRule
from masnet_mj.safety.sparse_qp import solve_sparse
from masnet_mj.safety.tuning import Tuning

#: daqp's "no bound" for the collision rows' lower side (what qpsolvers passes too).
NO_LOWER_BOUND = -1e30


class GroupQpError(MasnetError):
    """A group's QP has no solution (daqp's exit flag, an empty box, a non-finite input)."""


class GroupQp:
    """The QP of any group of the scene's robots.

    Args:
        weight: FrameTask weight w = cost^2 per slide joint. Shape (n, 2).
        damping: solve_ik's Levenberg-Marquardt damping on every dof.
        site_offset: Centre site minus slide-joint position per robot. Shape (n, 2) [m].
        lower: Lower end of each slide joint's range. Shape (n, 2) [m].
        upper: Upper end of each slide joint's range. Shape (n, 2) [m].
        step_limit: VelocityLimit's bound on |dq| per slide joint, v_max dt. Shape (n, 2) [m].
        hull_radius: Each robot's sphere hull radius. Shape (n,) [m].
        tuning: dt, min_distance, configuration_gain, collision_gain and detection_distance
            are read here.
    """

    def __init__(
        self,
        *,
        weight: np.ndarray,
        damping: float,
        site_offset: np.ndarray,
        lower: np.ndarray,
        upper: np.ndarray,
        step_limit: np.ndarray,
        hull_radius: np.ndarray,
        tuning: Tuning,
    ) -> None:
        self.weight = np.asarray(weight, dtype=float)
        self.hessian_diagonal = self.weight + damping
        self.site_offset = np.asarray(site_offset, dtype=float)
        self.lower = np.asarray(lower, dtype=float)
        self.upper = np.asarray(upper, dtype=float)
        self.step_limit = np.asarray(step_limit, dtype=float)
        self.lowest_step = -self.step_limit
        self.hull_radius = np.asarray(hull_radius, dtype=float)
        self.configuration_gain = tuning.configuration_gain
        #: The collision rows' bound (:mod:`~masnet_mj.safety.rows`).
        self.rule = RowRule(tuning)
        self.dt = tuning.dt

    def solve(
        self,
        members: np.ndarray,
        pairs: np.ndarray | PairGeometry,
        positions: np.ndarray,
        targets: np.ndarray,
        alpha: np.ndarray,
        fixed: np.ndarray | None = None,
    ) -> np.ndarray:
        """The group's velocity, solved apart from the other robots. Shape (k, 2) [m/s].

        Args:
            members: The group's robot indices, sorted. Shape (k,) int.
            pairs: Robot index pairs (i < j) of the group that may be in range, shape (m, 2)
                int, or those pairs measured at ``positions`` already (the tick's); pairs whose
                gap is not below the detection distance get no row.
            positions: Every robot's position (slide-joint qpos). Shape (n, 2) [m].
            targets: Every robot's target. Shape (n, 2) [m].
            alpha: Every robot's task gain. Shape (n,).
            fixed: Each member's step where the QP may not choose it (a coasting robot: both
                bounds there), NaN where it may; None for none. Shape (k, 2) [m].

        Raises:
            GroupQpError: If the QP has no solution.
        """
        p = positions[members]
        # -w alpha (target - site), site = p + offset; finite iff the inputs are (alpha > 0).
        cost = (
            self.weight[members]
            * alpha[members, None]
            * (p + self.site_offset[members] - targets[members])
        ).ravel()
        gain = self.configuration_gain
        lo = np.maximum(self.lowest_step[members], gain * (self.lower[members] - p)).ravel()
        hi = np.minimum(self.step_limit[members], gain * (self.upper[members] - p)).ravel()
        if fixed is not None:  # lo = hi: the step is given, not chosen
            given = fixed.ravel()
            lo = np.where(np.isnan(given), lo, given)
            hi = np.where(np.isnan(given), hi, given)
        # A robot beyond its joint range has an empty box: mink's QP is infeasible then.
        if not np.isfinite(cost).all() or (lo > hi).any():
            raise GroupQpError(f"the QP of a group of {len(members)} robots has no solution")
        rows, bound = self._collision_rows(members, pairs, positions)
        hessian = self.hessian_diagonal[members].ravel()
        if len(members) > SPARSE_ABOVE:
            assert isinstance(rows, sp.csc_matrix)
            x = solve_sparse(hessian, cost, rows, bound, lo, hi)
            if x is None:
                raise GroupQpError(f"piqp found no solution for a group of {len(members)} robots")
            return x.reshape(-1, 2) / self.dt
        x, _, exitflag, _ = daqp.solve(
            np.diag(hessian),
            cost,
            rows,
            np.concatenate([hi, bound]),
            np.concatenate([lo, np.full(len(bound), NO_LOWER_BOUND)]),
            np.zeros(len(cost) + len(bound), dtype=np.intc),
        )
        if exitflag <= 0:
            raise GroupQpError(f"daqp found no solution for a group of {len(members)} robots")
        return np.asarray(x).reshape(-1, 2) / self.dt

    def _collision_rows(
        self, members: np.ndarray, pairs: np.ndarray | PairGeometry, positions: np.ndarray
    ) -> tuple[np.ndarray | sp.csc_matrix, np.ndarray]:
        """CollisionAvoidanceLimit's rows over the group's dofs, shape (r, 2k) (sparse above
        :data:`SPARSE_ABOVE` robots), and bounds,
        shape (r,) [m of dq], for the pairs whose gap is below the detection distance."""
        pairs, normal, bound = self.pair_rows(pairs, positions)
        # Row r: +normal on the first robot's two dofs, -normal on the second's.
        slot = 2 * np.searchsorted(members, pairs)
        columns = slot[:, [0, 0, 1, 1]] + np.array([0, 1, 0, 1])
        values, shape = np.hstack([normal, -normal]), (len(pairs), 2 * len(members))
        if len(members) > SPARSE_ABOVE:
            # CSR with four entries a row, already sorted (slot of i < slot of j), to CSC.
            indptr = np.arange(0, 4 * len(pairs) + 1, 4)
            rows: np.ndarray | sp.csc_matrix = sp.csr_matrix(
                (values.ravel(), columns.ravel(), indptr), shape=shape
            ).tocsc()
        else:
            rows = np.zeros(shape)
            rows[np.arange(len(pairs))[:, None], columns] = values
        return rows, bound

    def pair_rows(
        self, pairs: np.ndarray | PairGeometry, positions: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The collision rows n . (dq_a - dq_b) <= bound (:mod:`~masnet_mj.safety.rows`) of
        the pairs whose gap is below the detection distance (mink's rule): those pairs (a, b),
        shape (r, 2) int, the unit normals n from a to b, shape (r, 2), and the bounds, shape
        (r,) [m of dq].

        Args:
            pairs: Robot index pairs that may be in range, shape (m, 2) int, or those pairs
                measured at ``positions`` already.
            positions: Every robot's position. Shape (n, 2) [m].
        """
        if not isinstance(pairs, PairGeometry):
            pairs = PairGeometry.of_hulls(positions, pairs, self.hull_radius)
        near = pairs.gap < self.rule.detection_distance
        if not near.all():
            pairs = pairs.take(near)
        return pairs.pairs, pairs.normals(), self.rule.bound(pairs.gap)
