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
from masnet_mj.safety.row_limit import HullPairsLimit
from masnet_mj.safety.tuning import Tuning

#: The QP solver mink hands its problem to; a dependency of the package.
SOLVER = "daqp"


def make_limits(
    model: mujoco.MjModel,
    dof_adr: np.ndarray,
    hull_geoms: np.ndarray,
    tuning: Tuning,
    *,
    collision: bool = True,
) -> tuple[mink.ConfigurationLimit, mink.VelocityLimit, HullPairsLimit | None]:
    """The QP's joint-range, speed and (for two robots or more, if ``collision``) collision
    limits.

    Walls: the collision limit (:class:`~masnet_mj.safety.row_limit.HullPairsLimit`) pairs
    robot hulls only, as mink's would (it drops every pair with a body welded to the world,
    and the walls are worldbody geoms). They are kept by the slide-joint
    ranges, which are the arena shrunk by the hull radius: ConfigurationLimit keeps the
    reference inside them, and MuJoCo's joint limits keep the robots there.

    Args:
        model: The compiled scene.
        dof_adr: qvel addresses of (slide_x, slide_y) per robot. Shape (n, 2) int.
        hull_geoms: Collision geom id of each robot's hull. Shape (n,) int.
        tuning: The gains, ``max_speed`` and ``min_distance``.
        collision: Whether to build the collision limit (the grouped path has no use for it).
    """
    joint_names = [model.joint(int(j)).name for j in model.dof_jntid[dof_adr.ravel()]]
    configuration_limit = mink.ConfigurationLimit(model, gain=tuning.configuration_gain)
    velocity_limit = mink.VelocityLimit(model, dict.fromkeys(joint_names, tuning.max_speed))
    if len(dof_adr) < 2 or not collision:
        return configuration_limit, velocity_limit, None
    return configuration_limit, velocity_limit, HullPairsLimit(model, hull_geoms, tuning)


class IkProblem:
    """mink's differential-IK problem over the robots of one model.

    Args:
        model: The compiled scene.
        qpos_adr: qpos addresses of (slide_x, slide_y) per robot. Shape (n, 2) int.
        dof_adr: Their qvel addresses. Shape (n, 2) int.
        sites: Name of each robot's centre site, in robot order.
        hull_geoms: Collision geom id of each robot's hull. Shape (n,) int.
        tuning: The limits' gains.
        collision: Whether to build the collision limit now (else :meth:`set_collision_limit`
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
        #: The ConfigurationLimit, VelocityLimit and collision limit (None for one robot, or
        #: not built yet: :meth:`set_collision_limit`).
        self.built_limits: tuple[
            mink.ConfigurationLimit, mink.VelocityLimit, HullPairsLimit | None
        ] = make_limits(model, self.dof_adr, hull_geoms, tuning, collision=collision)
        configuration_limit, velocity_limit, collision_limit = self.built_limits
        self.limits: list[mink.Limit] = [configuration_limit, velocity_limit]
        if collision_limit is not None:
            self.limits.append(collision_limit)

    def set_collision_limit(self, limit: HullPairsLimit) -> None:
        """Use ``limit`` as the collision limit (one not built yet)."""
        configuration_limit, velocity_limit, collision_limit = self.built_limits
        assert collision_limit is None, "the collision limit is built already"
        self.built_limits = (configuration_limit, velocity_limit, limit)
        self.limits.append(limit)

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
