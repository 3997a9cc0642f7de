"""Whether a mink scene has the shape :class:`~masnet_mj.safety.closed_form.SeparableStep`
solves in closed form, and the collision limit's pairs as robot indices; read once, at build.
"""

from __future__ import annotations

from collections.abc import Sequence

import mink
import mujoco
import numpy as np

from masnet_mj.safety.row_limit import HullPairsLimit
from masnet_mj.safety.tuning import Tuning


def kinematics_separate(
    model: mujoco.MjModel, data: mujoco.MjData, dof_adr: np.ndarray, site_ids: Sequence[int]
) -> bool:
    """Whether every joint slides, the robots' joints are all the dofs, and each centre site
    moves exactly with its own two joints, in a frame aligned with the world."""
    slide = mujoco.mjtJoint.mjJNT_SLIDE
    if model.nv != 2 * len(dof_adr) or not np.all(model.jnt_type == slide):
        return False
    jacp = np.empty((3, model.nv))
    for i, site in enumerate(site_ids):
        mujoco.mj_jacSite(model, data, jacp, None, site)
        expected = np.zeros((3, model.nv))
        expected[0, dof_adr[i, 0]] = expected[1, dof_adr[i, 1]] = 1.0
        if not np.array_equal(jacp, expected):
            return False
        if not np.allclose(data.site_xmat[site], np.eye(3).ravel(), rtol=0.0, atol=1e-15):
            return False
    return True


def hulls_are_matching_spheres(
    model: mujoco.MjModel, data: mujoco.MjData, qpos_adr: np.ndarray, hulls: np.ndarray
) -> bool:
    """Whether the hulls are spheres, each at the same offset from its robot's (q, 0).

    mj_geomDistance measures between hull centres in 3-D; with every hull at the same offset
    from its robot's (q, 0), that is the distance between the positions.
    """
    if not np.all(model.geom_type[hulls] == mujoco.mjtGeom.mjGEOM_SPHERE):
        return False
    hull_centre_offset = data.geom_xpos[hulls].copy()
    hull_centre_offset[:, :2] -= data.qpos[qpos_adr]
    return bool(np.all(hull_centre_offset == hull_centre_offset[0]))


def scene_separates(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    *,
    qpos_adr: np.ndarray,
    dof_adr: np.ndarray,
    site_ids: Sequence[int],
    hull_geoms: np.ndarray,
    tasks: Sequence[mink.FrameTask],
    configuration_limit: mink.ConfigurationLimit,
    tuning: Tuning,
) -> bool:
    """Whether the scene has the closed form's shape (:meth:`SeparableStep.build`): slide
    joints only, each centre site moving with its own two joints in a world-aligned frame,
    tasks without LM damping, the joint ranges' gain ``tuning``'s, matching sphere hulls. Then
    a collision row is a function of two centres alone (:mod:`~masnet_mj.safety.rows`), and
    the numpy rows of :mod:`~masnet_mj.safety.rows` are the QP's.

    Args: as :meth:`SeparableStep.build`'s; ``data`` with kinematics computed.
    """
    return (
        kinematics_separate(model, data, dof_adr, site_ids)
        and all(task.lm_damping == 0.0 for task in tasks)
        and configuration_limit.gain == tuning.configuration_gain
        and hulls_are_matching_spheres(model, data, qpos_adr, np.asarray(hull_geoms, dtype=int))
    )


def collision_pairs(
    model: mujoco.MjModel,
    hulls: np.ndarray,
    collision_limit: mink.Limit | None,
    tuning: Tuning,
) -> tuple[np.ndarray, np.ndarray] | None:
    """The collision limit's pairs as robot indices, shape (m, 2) int, and their radius sums,
    shape (m,) [m]; None when its rows are not the ones :meth:`SeparableStep.solve` evaluates.

    None for no limit (a single robot, or a grouped layer, whose pairs are each tick's): no
    pairs. A :class:`~masnet_mj.safety.row_limit.HullPairsLimit` over these hulls with these
    gains: every pair (i < j) of robots.
    """
    if collision_limit is None:
        return np.zeros((0, 2), dtype=int), np.zeros(0)
    if not (
        isinstance(collision_limit, HullPairsLimit)
        and np.array_equal(collision_limit.hulls, hulls)
        and collision_limit.gain == tuning.collision_gain
        and collision_limit.min_distance == tuning.min_distance
        and collision_limit.detection_distance == tuning.detection_distance
    ):
        return None
    radius = model.geom_size[hulls, 0]
    first, second = np.triu_indices(len(hulls), 1)
    return np.column_stack([first, second]), radius[first] + radius[second]
