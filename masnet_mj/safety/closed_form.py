"""mink's IK step in closed form, for slide-joint robots, whenever no collision row binds.

:class:`SeparableStep` is a fast path of :class:`~masnet_mj.safety.mink_layer.MinkSafety`'s QP,
kept honest by tests that compare it with the QP on random configurations and at every tick of
a real run (tests/test_safety_closed_form.py).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import mink
import mujoco
import numpy as np

from masnet_mj.safety.rows import PairGeometry, RowRule
from masnet_mj.safety.separable_scene import collision_pairs, scene_separates
from masnet_mj.safety.tuning import Tuning

#: solve_ik's Levenberg-Marquardt damping on every dof (mink's default, passed explicitly
#: because the closed form depends on it).
DAMPING = 1e-12


class SeparableStep:
    """mink's IK step in closed form, whenever no collision row binds.

    For robots on two slide joints each, mink's QP (as :class:`MinkSafety` builds it) is

        min_dq  sum_k (w_k + damping) dq_k^2 / 2 - w_k alpha_k e_k dq_k
        s.t.    lo_k <= dq_k <= hi_k,   G dq <= h,

    over the displacement dq = v dt, one k per slide joint: the centre site's translation
    Jacobian is the identity on the robot's own two joints and zero elsewhere, so each
    FrameTask (position cost c, weight w = c^2, no LM damping) adds w alpha (target - site)
    to one dof only; ``damping`` is solve_ik's Levenberg-Marquardt term; lo and hi are
    VelocityLimit's -+ max_speed dt and ConfigurationLimit's gain (range end - q); G dq <= h are
    the collision rows. Without the rows the problem is separable, and its optimum is
    dq* = clip(w alpha e / (w + damping), lo, hi). If dq* also satisfies every collision row, it
    is feasible for the full problem and optimal for a relaxation of it, hence the full problem's
    (unique, the objective being strictly convex) optimum. Otherwise :meth:`solve` returns None
    and the caller solves the QP.

    The rows are :mod:`~masnet_mj.safety.rows`' (the whole-scene QP's, from mj_geomDistance,
    :class:`~masnet_mj.safety.row_limit.HullPairsLimit`): for a pair (a, b) at centre distance
    d_c, gap d = d_c - r_a - r_b < detection distance and unit normal n from a to b,
    n . (dq_a - dq_b) <= gain (d - min_distance) / dt, negative within min_distance. Pairs out of
    range have no row.

    Construct it with :meth:`build`, which checks that the scene has this shape and reads the
    arrays below from mink's own tasks and limits, so that the rows are mink's rows.

    Args:
        site_offset: Centre site minus slide-joint position per robot. Shape (n, 2) [m].
        weight: Task weight w = c^2 per slide joint. Shape (n, 2).
        lower: Lower end of each slide joint's range. Shape (n, 2) [m].
        upper: Upper end of each slide joint's range. Shape (n, 2) [m].
        step_limit: VelocityLimit's bound on |dq| per slide joint. Shape (n, 2) [m].
        pairs: The collision pairs, as robot indices, in mink's order. Shape (m, 2) int.
        radius_sum: Sum of the two hull radii per pair. Shape (m,) [m].
        tuning: The gains mink's limits were built with; dt, min_distance,
            configuration_gain, collision_gain and detection_distance are read here.
    """

    #: A pair counts as in range up to this far beyond the detection distance [m], and a row as
    #: satisfied only with this much to spare [m of dq]: far above the rounding of the two
    #: computations (1e-16), so that the closed form is never taken where mink's own rows would
    #: disagree with it. Near-ties fall back to the QP, which gives the same answer anyway.
    RANGE_SLACK = 1e-9
    ROW_SLACK = 1e-12

    def __init__(
        self,
        *,
        site_offset: np.ndarray,
        weight: np.ndarray,
        lower: np.ndarray,
        upper: np.ndarray,
        step_limit: np.ndarray,
        pairs: np.ndarray,
        radius_sum: np.ndarray,
        tuning: Tuning,
    ) -> None:
        self.site_offset = site_offset
        self.weight = weight
        self.lower = lower
        self.upper = upper
        self.task_scale = weight / (weight + DAMPING)
        self.step_limit = step_limit
        self.configuration_gain = tuning.configuration_gain
        self.first, self.second = pairs[:, 0], pairs[:, 1]
        self.radius_sum = radius_sum
        self.dt = tuning.dt
        # Folded constants of solve().
        self.lowest_step = -step_limit
        self.lower_scaled = tuning.configuration_gain * lower
        self.upper_scaled = tuning.configuration_gain * upper
        self._inner_low, self._inner_high = _inner_band(
            self.lower_scaled, self.upper_scaled, step_limit
        )
        #: The collision rows' bound (:mod:`~masnet_mj.safety.rows`).
        self.rule = RowRule(tuning)
        self.detection_distance = tuning.detection_distance
        self.tuning = tuning
        # Caches of solve_gains (the last gains' alpha) and _any_binds (of the last pairs).
        self._gains_key: tuple[str, tuple[int, ...], bytes] | None = None
        self._alpha = self._task_gain = np.zeros(0)
        self._pairs_of: tuple[np.ndarray, np.ndarray] | None = None
        self._far, self._every_pair = 0.0, False
        #: The positions of the last :meth:`solve` that reached the collision rows, and the
        #: smallest centre distance of two robots there, when the pairs are every pair: the
        #: arithmetic of metrics.min_pair_distance, so the same float. Else None.
        self.closest: tuple[np.ndarray, float] | None = None

    @classmethod
    def build(
        cls,
        model: mujoco.MjModel,
        data: mujoco.MjData,
        *,
        qpos_adr: np.ndarray,
        dof_adr: np.ndarray,
        site_ids: Sequence[int],
        hull_geoms: np.ndarray,
        tasks: Sequence[mink.FrameTask],
        limits: tuple[mink.ConfigurationLimit, mink.VelocityLimit, mink.Limit | None],
        tuning: Tuning,
    ) -> SeparableStep | None:
        """The closed form of mink's QP over these tasks and limits, or None if it does not apply.

        It applies when every joint of the model is a slide joint (so Jacobians and orientations
        do not depend on q), each robot's two joints are all the dofs it moves, its centre site's
        translation Jacobian is the identity on them and its frame is aligned with the world
        (mink's task Jacobian is in the site frame), the tasks have no LM damping, the hulls are
        spheres, and the limits are built with ``tuning``'s gains and no bound relaxation.

        Args:
            model: The compiled scene.
            data: Its data, with kinematics computed (mink's ``Configuration.update``).
            qpos_adr: qpos addresses of (slide_x, slide_y) per robot. Shape (n, 2) int.
            dof_adr: Their qvel addresses. Shape (n, 2) int.
            site_ids: Each robot's centre site id, in robot order.
            hull_geoms: Collision geom id of each robot's hull. Shape (n,) int.
            tasks: The robots' FrameTasks, in robot order.
            limits: The QP's ConfigurationLimit, VelocityLimit and collision limit (a
                :class:`~masnet_mj.safety.row_limit.HullPairsLimit`, or None: no pairs, for a
                single robot or a grouped layer).
            tuning: The gains the limits were built with.
        """
        configuration_limit, velocity_limit, collision_limit = limits
        hulls = np.asarray(hull_geoms, dtype=int)
        if not scene_separates(
            model,
            data,
            qpos_adr=qpos_adr,
            dof_adr=dof_adr,
            site_ids=site_ids,
            hull_geoms=hulls,
            tasks=tasks,
            configuration_limit=configuration_limit,
            tuning=tuning,
        ):
            return None
        rows = collision_pairs(model, hulls, collision_limit, tuning)
        if rows is None:
            return None
        q = data.qpos[qpos_adr]
        step_limit = np.full(model.nv, np.inf)
        step_limit[velocity_limit.indices] = velocity_limit.limit * tuning.dt
        return cls(
            site_offset=data.site_xpos[list(site_ids), :2] - q,
            weight=np.array([task.cost[:2] for task in tasks]) ** 2,
            lower=configuration_limit.lower[qpos_adr],
            upper=configuration_limit.upper[qpos_adr],
            step_limit=step_limit[dof_adr],
            pairs=rows[0],
            radius_sum=rows[1],
            tuning=tuning,
        )

    def solve(
        self, positions: np.ndarray, targets: np.ndarray, alpha: np.ndarray
    ) -> np.ndarray | None:
        """The QP's velocity, if no collision row binds; else None.

        Args:
            positions: Robot positions p (the slide joints' qpos). Shape (n, 2) [m].
            targets: The tasks' targets. Shape (n, 2) [m].
            alpha: Task gain per robot. Shape (n,).

        Returns:
            The velocity v = dq / dt per robot, shape (n, 2) [m/s], or None when the closed
            form is not the QP's optimum (or cannot be trusted: non-finite input, a box that is
            empty, hulls that overlap).
        """
        return self._solve(positions, targets, alpha, self.task_scale * alpha[:, None])

    def solve_gains(
        self, positions: np.ndarray, targets: np.ndarray, gains: np.ndarray
    ) -> np.ndarray | None:
        """:meth:`solve` with alpha = ``tuning.approach_fraction(gains)`` (gains: the policy's
        factor on kp per robot, shape (n,)). alpha and ``task_scale * alpha[:, None]`` are kept
        while the gains are the same floats (dtype, shape and bytes), under CVT every tick."""
        gains = np.asarray(gains)
        key = (gains.dtype.str, gains.shape, gains.tobytes())
        if key != self._gains_key:
            self._alpha = self.tuning.approach_fraction(gains)
            self._task_gain = self.task_scale * self._alpha[:, None]
            self._gains_key = key
        return self._solve(positions, targets, self._alpha, self._task_gain)

    def _solve(
        self, positions: np.ndarray, targets: np.ndarray, alpha: np.ndarray, task_gain: np.ndarray
    ) -> np.ndarray | None:
        """:meth:`solve` given ``task_gain = task_scale * alpha[:, None]``: the arithmetic of
        steps() and binding() in fewer numpy calls (each costs more in overhead than in
        arithmetic here), with whole-array tests that are sufficient conditions; where one
        fails, steps() and binding() decide."""
        # What this call measures of these positions, if it gets that far: never a value
        # of an earlier call's positions (Reference.closest hands it on as theirs).
        self.closest = None
        step = task_gain * (targets - positions - self.site_offset)
        scaled = self.configuration_gain * positions
        # (ufunc reduces over every axis: what ndarray.min, .max, .sum and .all call, without
        # their Python wrappers.)
        if (
            np.minimum.reduce(scaled, axis=None) >= self._inner_low
            and np.maximum.reduce(scaled, axis=None) <= self._inner_high
        ):
            # Every robot inside the band where no range end is within a step (see
            # _inner_band): steps()'s lo and hi are exactly the velocity box, and lo < hi.
            lo, hi, box = self.lowest_step, self.step_limit, True
        else:
            lo = np.maximum(self.lowest_step, self.lower_scaled - scaled)
            hi = np.minimum(self.step_limit, self.upper_scaled - scaled)
            box = np.logical_and.reduce(lo <= hi, axis=None)
        # steps() trusts every robot iff every step is finite and lo <= hi everywhere; a
        # finite sum has finite terms (one that overflows only sends us to steps()).
        if not (math.isfinite(np.add.reduce(step, axis=None)) and box):
            step, trusted = self.steps(positions, targets, alpha)
            if not trusted.all():
                return None
        else:
            # np.clip(step, lo, hi) with lo <= hi: max then min, the same floats.
            step = np.minimum(np.maximum(step, lo), hi)
        if len(self.first) and self._any_binds(positions, step):
            return None
        return step / self.dt

    def _any_binds(self, positions: np.ndarray, step: np.ndarray) -> bool:
        """``binding(positions, step, first, second).any()``. binding() takes a pair as in
        range when sqrt(offset . offset) < radius_sum + detection_distance + RANGE_SLACK. Here
        offset . offset is x*x + y*y (a few ulps from binding's einsum, whatever its order);
        sqrt is monotone, so when the smallest distance is not below the largest bound with
        1e-12 (relative) to spare, no pair is in range and none binds. Otherwise (and for a
        NaN) binding() decides. Records :attr:`closest` on the way."""
        known = self._pairs_of
        if known is None or known[0] is not self.first or known[1] is not self.radius_sum:
            self._learn_pairs()  # MinkSafety replaces the arrays, never writes into them
        offset = positions.take(self.second, axis=0) - positions.take(self.first, axis=0)
        offset *= offset
        # min over the pairs of x*x + y*y (x = x_b - x_a = -(x_a - x_b) exactly), then sqrt:
        # metrics.min_pair_distance's operations on the same pairs.
        closest = math.sqrt(np.minimum.reduce(np.add.reduce(offset, axis=1)))
        self.closest = (positions, closest) if self._every_pair else None
        if closest >= self._far:
            return False
        return bool(self.binding(positions, step, self.first, self.second).any())

    def _learn_pairs(self) -> None:
        """_any_binds' bound, and whether the pairs are every pair of robots, once each."""
        first, second = self.first, self.second
        bound = float(np.max(self.radius_sum + self.detection_distance + self.RANGE_SLACK))
        self._far = bound * (1.0 + 1e-12)
        n = len(self.site_offset)
        keys = np.minimum(first, second) * n + np.maximum(first, second)
        self._every_pair = bool(
            len(first) == n * (n - 1) // 2
            and np.all(first != second)
            and len(np.unique(keys)) == len(first)
        )
        self._pairs_of = (first, self.radius_sum)

    def steps(
        self, positions: np.ndarray, targets: np.ndarray, alpha: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Each robot's optimum with the collision rows dropped: its clipped task step.

        Args:
            positions: Robot positions p (the slide joints' qpos). Shape (n, 2) [m].
            targets: The tasks' targets. Shape (n, 2) [m].
            alpha: Task gain per robot. Shape (n,).

        Returns:
            The displacement dq per robot, shape (n, 2) [m], zero where it cannot be trusted,
            and whether it can, shape (n,) bool: not for a non-finite input, nor for a box that
            is empty (a robot pushed beyond its joint range makes the QP infeasible, and mink
            reports that itself).
        """
        step = self.goal(positions, targets, alpha)
        lo, hi = self.box(positions)
        trusted = np.isfinite(step).all(axis=1) & (lo <= hi).all(axis=1)
        step = np.clip(step, lo, hi)
        step[~trusted] = 0.0
        return step, trusted

    def goal(self, positions: np.ndarray, targets: np.ndarray, alpha: np.ndarray) -> np.ndarray:
        """Each robot's task step before its box, w alpha e / (w + damping): the minimiser of its
        own cost. Shapes (n, 2) [m], (n, 2) [m], (n,) -> (n, 2) [m]."""
        return self.task_scale * alpha[:, None] * (targets - positions - self.site_offset)

    def box(self, positions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """VelocityLimit's and ConfigurationLimit's bounds on each dof's step, lo and hi,
        each shape (n, 2) [m]; lo > hi where a robot is beyond its joint range."""
        scaled = self.configuration_gain * positions
        lo = np.maximum(self.lowest_step, self.lower_scaled - scaled)
        hi = np.minimum(self.step_limit, self.upper_scaled - scaled)
        return lo, hi

    def binding(
        self,
        positions: np.ndarray,
        step: np.ndarray,
        first: np.ndarray,
        second: np.ndarray,
        radius_sum: np.ndarray | None = None,
    ) -> np.ndarray:
        """Which pairs' collision rows the displacement does not meet with ROW_SLACK to spare.

        A pair out of range has no row and never binds; touching or overlapping hulls always
        do (mink's normal flips or is undefined there).

        Args:
            positions: Robot positions p. Shape (n, 2) [m].
            step: Displacement dq per robot. Shape (n, 2) [m].
            first: First robot of each pair (mink's order: the row's normal points from it to
                the second). Shape (m,) int.
            second: Second robot of each pair. Shape (m,) int.
            radius_sum: Sum of the two hull radii per pair, shape (m,) [m]; None for this
                step's own pairs.

        Returns:
            Shape (m,) bool.
        """
        if radius_sum is None:
            radius_sum = self.radius_sum
        return self.binds(PairGeometry.measure(positions, first, second, radius_sum), step)

    def binds(self, pairs: PairGeometry, step: np.ndarray) -> np.ndarray:
        """:meth:`binding` of pairs measured already (this tick's, :mod:`~masnet_mj.safety.rows`)
        at the displacement ``step`` (shape (n, 2) [m]). Shape (m,) bool."""
        binds = np.zeros(len(pairs.first), dtype=bool)
        near = np.flatnonzero(self.rule.in_range(pairs, self.RANGE_SLACK))
        if not near.size:
            return binds
        pairs = pairs.take(near)
        # A row's room, negative within min_distance (the pair must separate); gap <= 0
        # always binds (mink's normal flips or is undefined there).
        room = self.rule.room(pairs.gap)
        binds[near] = (pairs.gap <= 0.0) | (pairs.closing(step) > room - self.ROW_SLACK)
        return binds


def _inner_band(
    lower_scaled: np.ndarray, upper_scaled: np.ndarray, step_limit: np.ndarray
) -> tuple[float, float]:
    """Bounds on ``scaled = configuration_gain * q`` within which steps()'s lo and hi are the
    velocity box -L, L of every slide joint: scaled >= lower_scaled + L (in reals) gives
    lower_scaled - scaled <= -L, rounded too (rounding is monotone), so the max is -L; likewise
    above. Each bound is moved inward by 1e-12 (relative), far beyond the rounding of its sum.
    Needs every L finite and positive (-L no signed zero, lo < hi), else the band is empty."""
    if not (np.all(np.isfinite(step_limit)) and np.all(step_limit > 0.0)) or not step_limit.size:
        return math.inf, -math.inf
    low = float(np.max(lower_scaled + step_limit))
    high = float(np.min(upper_scaled - step_limit))
    return low + 1e-12 * (1.0 + abs(low)), high - 1e-12 * (1.0 + abs(high))
