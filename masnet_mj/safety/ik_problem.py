"""mink's IK problem over a set of robots: one FrameTask per robot, the joint-range, speed and
collision limits, solved for one control period.

The whole-scene QP of :class:`~masnet_mj.safety.mink_layer.MinkSafety` is one
:class:`IkProblem` over the scene's model. tests/mink_groups.py builds one per group of robots,
over a scene of that many robots: the reference that the grouped path's numpy QP
(:class:`~masnet_mj.safety.group_qp.GroupQp`) is tested against.
"""

from __future__ import annotations

from collections.abc import Sequence

import mink
import mujoco
import numpy as np

from masnet_mj.safety.closed_form import DAMPING
from masnet_mj.safety.rows import RowRule
from masnet_mj.safety.tuning import Tuning

#: The QP solver mink hands its problem to; a dependency of the package.
SOLVER = "daqp"


class ActivePairs(mink.Limit):
    """A collision limit with the rows of out-of-range pairs removed.

    mink's CollisionAvoidanceLimit writes one row per candidate pair, with an infinite bound for
    every pair farther apart than its detection distance (its broadphase has already skipped
    their narrow phase). With n robots that is n (n - 1) / 2 rows, nearly all inactive, which the
    dense QP solver would carry through every iteration; only the finite rows reach the QP.
    (Building a new limit each tick from the pairs in range gives the same rows, but its
    per-pair set-up in Python costs more than it saves; figures in docs/safety.md.)
    """

    def __init__(self, limit: mink.CollisionAvoidanceLimit) -> None:
        self.limit = limit
        #: The geoms of each row, in mink's row order. Shape (r, 2) int.
        self.row_geoms = np.array(limit.geom_id_pairs, dtype=np.intp).reshape(-1, 2)
        #: Rows dropped because one of their geoms left the scene. Shape (r,) bool.
        self.dropped = np.zeros(len(self.row_geoms), dtype=bool)

    def drop_geom(self, geom: int) -> None:
        """Drop the rows of every pair with ``geom`` (a robot removed from the scene)."""
        self.dropped |= (self.row_geoms == geom).any(axis=1)

    def compute_qp_inequalities(
        self, configuration: mink.Configuration, dt: float
    ) -> mink.Constraint:
        G, h = self.limit.compute_qp_inequalities(configuration, dt)
        assert G is not None and h is not None
        active = np.isfinite(h) & ~self.dropped
        if not active.any():
            return mink.Constraint()
        return mink.Constraint(G=G[active], h=h[active])


def make_limits(
    model: mujoco.MjModel,
    dof_adr: np.ndarray,
    hull_geoms: np.ndarray,
    tuning: Tuning,
    *,
    collision: bool = True,
) -> tuple[mink.ConfigurationLimit, mink.VelocityLimit, mink.CollisionAvoidanceLimit | None]:
    """The QP's joint-range, speed and (for two robots or more, if ``collision``) collision
    limits.

    Walls: mink drops every collision pair with a body welded to the world (the walls are
    worldbody geoms), so walls are not collision pairs here. They are kept by the slide-joint
    ranges, which are the arena shrunk by the hull radius: ConfigurationLimit keeps the
    reference inside them, and MuJoCo's joint limits keep the robots there.

    Args:
        model: The compiled scene.
        dof_adr: qvel addresses of (slide_x, slide_y) per robot. Shape (n, 2) int.
        hull_geoms: Collision geom id of each robot's hull. Shape (n,) int.
        tuning: The gains, ``max_speed`` and ``min_distance``.
        collision: Whether to build the collision limit (one candidate pair per two robots:
            n (n - 1) / 2 of them, seconds at 1000 robots; the grouped path has no use for it).
    """
    joint_names = [model.joint(int(j)).name for j in model.dof_jntid[dof_adr.ravel()]]
    configuration_limit = mink.ConfigurationLimit(model, gain=tuning.configuration_gain)
    velocity_limit = mink.VelocityLimit(model, dict.fromkeys(joint_names, tuning.max_speed))
    if len(dof_adr) < 2 or not collision:
        return configuration_limit, velocity_limit, None
    return configuration_limit, velocity_limit, make_collision_limit(model, hull_geoms, tuning)


def make_collision_limit(
    model: mujoco.MjModel, hull_geoms: np.ndarray, tuning: Tuning
) -> mink.CollisionAvoidanceLimit:
    """mink's collision limit over every pair of the robots' hulls (see :func:`make_limits`),
    its rows pushing apart within the minimum distance (:class:`SeparatingCollisionLimit`)."""
    hulls = [int(g) for g in hull_geoms]
    return SeparatingCollisionLimit(model, [(hulls, hulls)], tuning)


class SeparatingCollisionLimit(mink.CollisionAvoidanceLimit):
    """mink's CollisionAvoidanceLimit, whose row keeps the bound gain (d - d_min) / dt also
    within the minimum distance (0 <= d < d_min), where mink's bound is 0: there the row asks
    the pair to separate at the rate at which it may close outside, rather than only not to
    close.

    Why: the PD law follows a reference r = p + v dt at the steady velocity
    v (1 + kp g dt / kd), and g is the policy's gain per robot (the encroach gain differs), so
    two robots held at zero relative normal velocity by a bound of 0 drift together at a
    fraction of their speed, and touch in a crowd that pushes one along ahead of another
    (docs/safety.md). The rows outside the minimum distance, and every row while no pair is
    within it (every stored reference run), are mink's.
    """

    #: What the closed form and the group QPs check before reproducing these rows.
    separates_within_min_distance = True

    def __init__(
        self,
        model: mujoco.MjModel,
        geom_pairs: list[tuple[list[int], list[int]]],
        tuning: Tuning,
    ) -> None:
        super().__init__(
            model,
            geom_pairs,
            gain=tuning.collision_gain,
            minimum_distance_from_collisions=tuning.min_distance,
            collision_detection_distance=tuning.detection_distance,
        )
        #: The bound within the minimum distance: every solver's (:mod:`~masnet_mj.safety.rows`).
        self.rule = RowRule(tuning)

    def compute_qp_inequalities(
        self, configuration: mink.Configuration, dt: float
    ) -> mink.Constraint:
        constraint = super().compute_qp_inequalities(configuration, dt)
        h, G = constraint.h, constraint.G
        assert h is not None and G is not None
        # mink's rows within the minimum distance have bound == relaxation (0); their distance
        # is measured again by mink's own call.
        within = np.flatnonzero((h == self.bound_relaxation) & G.any(axis=1))
        fromto = np.empty(6)
        for idx in within:
            a, b = self.geom_id_pairs[idx]
            d = mujoco.mj_geomDistance(
                self.model, configuration.data, a, b, self.collision_detection_distance, fromto
            )
            if 0.0 <= d < self.minimum_distance_from_collisions:
                h[idx] = self.rule.room(d)
        return constraint


class IkProblem:
    """mink's differential-IK problem over the robots of one model.

    Args:
        model: The compiled scene.
        qpos_adr: qpos addresses of (slide_x, slide_y) per robot. Shape (n, 2) int.
        dof_adr: Their qvel addresses. Shape (n, 2) int.
        sites: Name of each robot's centre site, in robot order.
        hull_geoms: Collision geom id of each robot's hull. Shape (n,) int.
        tuning: The limits' gains.
        collision: Whether to build the collision limit now (else :meth:`add_collision_limit`
            may add it later).
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        qpos_adr: np.ndarray,
        dof_adr: np.ndarray,
        sites: Sequence[str],
        hull_geoms: np.ndarray,
        tuning: Tuning,
        *,
        collision: bool = True,
    ) -> None:
        self.qpos_adr = np.asarray(qpos_adr)
        self.dof_adr = np.asarray(dof_adr)
        self.dt = tuning.dt
        self.configuration = mink.Configuration(model)
        self.q = self.configuration.data.qpos.copy()
        self.site_ids = [model.site(name).id for name in sites]
        self.tasks = [
            mink.FrameTask(name, "site", position_cost=1.0, orientation_cost=0.0) for name in sites
        ]
        #: The ConfigurationLimit, VelocityLimit and CollisionAvoidanceLimit (None for one
        #: robot, or not built yet) as mink builds them.
        self.built_limits = make_limits(
            model, self.dof_adr, hull_geoms, tuning, collision=collision
        )
        configuration_limit, velocity_limit, collision_limit = self.built_limits
        self.limits: list[mink.Limit] = [configuration_limit, velocity_limit]
        if collision_limit is not None:
            self.limits.append(ActivePairs(collision_limit))

    def add_collision_limit(
        self, model: mujoco.MjModel, hull_geoms: np.ndarray, tuning: Tuning
    ) -> None:
        """Build the collision limit if it was not built (for two robots or more)."""
        configuration_limit, velocity_limit, collision_limit = self.built_limits
        if collision_limit is not None or len(self.dof_adr) < 2:
            return
        collision_limit = make_collision_limit(model, hull_geoms, tuning)
        self.built_limits = (configuration_limit, velocity_limit, collision_limit)
        self.limits.append(ActivePairs(collision_limit))

    def solve(self, positions: np.ndarray, targets: np.ndarray, alpha: np.ndarray) -> np.ndarray:
        """The solved velocity per robot. Shape (n, 2) [m/s].

        Args:
            positions: Robot positions p. Shape (n, 2) [m].
            targets: The tasks' targets. Shape (n, 2) [m].
            alpha: Task gain per robot. Shape (n,).

        Raises:
            Whatever mink or the solver raise (see :meth:`MinkSafety.filter`).
        """
        configuration = self.configuration
        self.q[self.qpos_adr] = positions
        configuration.update(self.q)
        site_z = configuration.data.site_xpos[self.site_ids, 2]
        for task, target, z, gain in zip(self.tasks, targets, site_z, alpha, strict=True):
            task.set_target(mink.SE3.from_translation(np.array([target[0], target[1], z])))
            task.gain = float(gain)
        v = mink.solve_ik(
            configuration, self.tasks, self.dt, SOLVER, damping=DAMPING, limits=self.limits
        )
        return v[self.dof_adr]
