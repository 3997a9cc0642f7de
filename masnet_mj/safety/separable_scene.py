"""Whether a mink scene has the shape :class:`~masnet_mj.safety.closed_form.SeparableStep`
solves in closed form, and mink's collision pairs as robot indices; read once, at build.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import mujoco
import numpy as np

from masnet_mj.safety.tuning import Tuning

if TYPE_CHECKING:  # mink's types only: the modules that run mink are closed_form's users
    import mink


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


def collision_pairs(
    model: mujoco.MjModel,
    hulls: np.ndarray,
    collision_limit: mink.CollisionAvoidanceLimit | None,
    tuning: Tuning,
) -> tuple[np.ndarray, np.ndarray] | None:
    """mink's collision pairs as robot indices, shape (m, 2) int, and their radius sums, shape
    (m,) [m]; None when mink's rows are not the ones :meth:`SeparableStep.solve` evaluates."""
    if collision_limit is None:  # a single robot: no pairs, no rows
        return np.zeros((0, 2), dtype=int), np.zeros(0)
    if (
        collision_limit.gain != tuning.collision_gain
        or collision_limit.collision_detection_distance != tuning.detection_distance
        or collision_limit.minimum_distance_from_collisions != tuning.min_distance
        or collision_limit.bound_relaxation != 0.0
        # rows that separate within the minimum distance (ik_problem.SeparatingCollisionLimit)
        or not getattr(collision_limit, "separates_within_min_distance", False)
    ):
        return None
    robot_of_geom = {int(g): i for i, g in enumerate(hulls)}
    # mink's own pair list, in its (lower geom id, higher geom id) order, so that the rows are
    # its rows; a pair with a non-hull geom would have rows this does not know.
    geom_pairs = collision_limit.geom_id_pairs
    if any(a not in robot_of_geom or b not in robot_of_geom for a, b in geom_pairs):
        return None
    pairs = np.array(
        [(robot_of_geom[a], robot_of_geom[b]) for a, b in geom_pairs], dtype=int
    ).reshape(-1, 2)
    radius = model.geom_size[hulls, 0]
    return pairs, radius[pairs[:, 0]] + radius[pairs[:, 1]]
