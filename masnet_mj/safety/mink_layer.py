"""The mink safety layer: one differential-IK step per tick keeps the references collision-free,
inside the arena and speed-limited.

With :mod:`masnet_mj.safety.closed_form`, the only modules that import mink.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import TYPE_CHECKING

import mink
import numpy as np
import qpsolvers

from masnet_mj.exceptions import MasnetError
from masnet_mj.safety.base import Reference, ReferenceFilter, hold
from masnet_mj.safety.closed_form import DAMPING, SeparableStep
from masnet_mj.safety.tuning import Tuning, derive_tuning

if TYPE_CHECKING:
    import mujoco

#: The QP solver mink hands its problem to; a dependency of the package.
SOLVER = "daqp"


class _ActivePairs(mink.Limit):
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

    def compute_qp_inequalities(
        self, configuration: mink.Configuration, dt: float
    ) -> mink.Constraint:
        G, h = self.limit.compute_qp_inequalities(configuration, dt)
        assert G is not None and h is not None
        active = np.isfinite(h)
        if not active.any():
            return mink.Constraint()
        return mink.Constraint(G=G[active], h=h[active])


class MinkSafety(ReferenceFilter):
    """Collision-free, bounded, speed-limited references from one mink IK step per tick.

    One :class:`mink.Configuration` holds the whole scene. Each robot has a
    :class:`mink.FrameTask` on its ``center`` site (position cost only; the robots have no
    orientation degree of freedom). The limits are a :class:`mink.ConfigurationLimit` (the
    slide-joint ranges, which are the arena shrunk by the hull radius), a
    :class:`mink.VelocityLimit` (``max_speed`` on each slide joint) and a
    :class:`mink.CollisionAvoidanceLimit` over every robot-robot pair of hulls, which keeps
    ``min_distance`` between hull surfaces. The QP gives a velocity v over one control period
    dt; the reference is r = p + v dt with reference velocity v. Where no collision row binds,
    :class:`~masnet_mj.safety.closed_form.SeparableStep` gives that QP's solution in closed
    form and the QP is skipped.

    The limits' gains are derived from the PD law that tracks the reference, so that the layer
    needs no further keys: see :func:`~masnet_mj.safety.tuning.derive_tuning`.

    Args:
        model: The compiled scene.
        qpos_adr: qpos addresses of (slide_x, slide_y) per robot. Shape (n, 2) int.
        dof_adr: Their qvel addresses. Shape (n, 2) int.
        sites: Name of each robot's centre site, in robot order.
        hull_geoms: Collision geom id of each robot's hull. Shape (n,) int.
        control_period: dt, the time the reference is held [s].
        max_speed: Largest reference speed along each axis [m/s].
        min_distance: Smallest gap left between two hull surfaces [m].
        kp: PD proportional gain of eq. 8 [1/s^2].
        kd: PD derivative gain of eq. 8 [1/s]; must be positive, since the PD law follows the
            reference velocity through it.
        fast_path: Try the closed-form step before the QP (same result; off only to measure or
            test the full solve).

    Raises:
        MasnetError: If the QP solver is not installed or kd is not positive.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        qpos_adr: np.ndarray,
        dof_adr: np.ndarray,
        sites: Sequence[str],
        hull_geoms: np.ndarray,
        *,
        control_period: float,
        max_speed: float,
        min_distance: float,
        kp: float,
        kd: float,
        fast_path: bool = True,
    ) -> None:
        if SOLVER not in qpsolvers.available_solvers:
            raise MasnetError(
                f"safety.mode = 'mink' needs the QP solver {SOLVER!r}. "
                f"Available: {', '.join(qpsolvers.available_solvers) or 'none'}"
            )
        #: The limits' gains, derived from the PD law.
        self.tuning = derive_tuning(
            kp=kp, kd=kd, dt=control_period, max_speed=max_speed, min_distance=min_distance
        )
        self.qpos_adr = np.asarray(qpos_adr)
        self.dof_adr = np.asarray(dof_adr)
        self.configuration = mink.Configuration(model)
        self._q = self.configuration.data.qpos.copy()
        self._site_ids = [model.site(name).id for name in sites]
        self.tasks = [
            mink.FrameTask(name, "site", position_cost=1.0, orientation_cost=0.0) for name in sites
        ]
        limits = _limits(model, self.dof_adr, hull_geoms, self.tuning)
        self.limits: list[mink.Limit] = [limits[0], limits[1]]
        if limits[2] is not None:
            self.limits.append(_ActivePairs(limits[2]))

        #: Whether :meth:`filter` tries the closed form before the QP; a scene it does not apply
        #: to (see :meth:`SeparableStep.build`) always takes the QP.
        self.fast_path = fast_path
        self.configuration.update(self._q)
        self._separable = SeparableStep.build(
            model,
            self.configuration.data,
            qpos_adr=self.qpos_adr,
            dof_adr=self.dof_adr,
            site_ids=self._site_ids,
            hull_geoms=hull_geoms,
            tasks=self.tasks,
            limits=limits,
            tuning=self.tuning,
        )
        #: Ticks solved by the closed form, and by mink's QP (the fast path's checks failed or
        #: it is off), since construction.
        self.fast_solves = 0
        self.qp_solves = 0

    @property
    def dt(self) -> float:
        """The control period, the time a reference is held [s]."""
        return self.tuning.dt

    @property
    def approach_rate(self) -> float:
        """Rate [1/s] at which a reference may close what is left of a gap (see
        :class:`~masnet_mj.safety.tuning.Tuning`)."""
        return self.tuning.approach_rate

    @property
    def detection_distance(self) -> float:
        """Gap between hull surfaces [m] within which a pair's constraint enters the QP."""
        return self.tuning.detection_distance

    def approach_fraction(self, gains: np.ndarray) -> np.ndarray:
        """mink's task gain per robot; see :meth:`Tuning.approach_fraction`. Shape (n,)."""
        return self.tuning.approach_fraction(gains)

    def filter(
        self, positions: np.ndarray, velocities: np.ndarray, targets: np.ndarray, gains: np.ndarray
    ) -> Reference:
        """One IK step; on any solver failure every robot holds its position this tick.

        Args:
            positions: Robot positions p. Shape (n, 2) [m].
            velocities: Unused: mink works on positions; the PD law damps velocities.
            targets: The policy's targets. Shape (n, 2) [m].
            gains: The policy's factor on kp per robot. Shape (n,).
        """
        started = time.perf_counter()
        if self.fast_path and self._separable is not None:
            fast = self._separable.solve(positions, targets, self.approach_fraction(gains))
            if fast is not None:
                self.fast_solves += 1
                return Reference(
                    positions=positions + fast * self.dt,
                    velocities=fast,
                    failed=False,
                    solve_ms=_ms_since(started),
                )
        self.qp_solves += 1
        try:
            v = self._solve(positions, targets, gains)
        except (mink.MinkError, qpsolvers.QPError, ValueError, np.linalg.LinAlgError):
            return hold(positions, _ms_since(started))
        if not np.all(np.isfinite(v)):
            return hold(positions, _ms_since(started))
        return Reference(
            positions=positions + v * self.dt,
            velocities=v,
            failed=False,
            solve_ms=_ms_since(started),
        )

    def _solve(self, positions: np.ndarray, targets: np.ndarray, gains: np.ndarray) -> np.ndarray:
        """The solved velocity per robot. Shape (n, 2) [m/s]."""
        configuration = self.configuration
        self._q[self.qpos_adr] = positions
        configuration.update(self._q)
        site_z = configuration.data.site_xpos[self._site_ids, 2]
        for task, target, z, alpha in zip(
            self.tasks, targets, site_z, self.approach_fraction(gains), strict=True
        ):
            task.set_target(mink.SE3.from_translation(np.array([target[0], target[1], z])))
            task.gain = float(alpha)
        v = mink.solve_ik(
            configuration, self.tasks, self.dt, SOLVER, damping=DAMPING, limits=self.limits
        )
        return v[self.dof_adr]


def _limits(
    model: mujoco.MjModel, dof_adr: np.ndarray, hull_geoms: np.ndarray, tuning: Tuning
) -> tuple[mink.ConfigurationLimit, mink.VelocityLimit, mink.CollisionAvoidanceLimit | None]:
    """The QP's joint-range, speed and (for two robots or more) collision limits.

    Walls: mink drops every collision pair with a body welded to the world (the walls are
    worldbody geoms), so walls are not collision pairs here. They are kept by the slide-joint
    ranges, which are the arena shrunk by the hull radius: ConfigurationLimit keeps the
    reference inside them, and MuJoCo's joint limits keep the robots there.

    Args:
        model: The compiled scene.
        dof_adr: qvel addresses of (slide_x, slide_y) per robot. Shape (n, 2) int.
        hull_geoms: Collision geom id of each robot's hull. Shape (n,) int.
        tuning: The gains, ``max_speed`` and ``min_distance``.
    """
    joint_names = [model.joint(int(j)).name for j in model.dof_jntid[dof_adr.ravel()]]
    configuration_limit = mink.ConfigurationLimit(model, gain=tuning.configuration_gain)
    velocity_limit = mink.VelocityLimit(model, dict.fromkeys(joint_names, tuning.max_speed))
    if len(dof_adr) < 2:
        return configuration_limit, velocity_limit, None
    hulls = [int(g) for g in hull_geoms]
    collision_limit = mink.CollisionAvoidanceLimit(
        model,
        [(hulls, hulls)],
        gain=tuning.collision_gain,
        minimum_distance_from_collisions=tuning.min_distance,
        collision_detection_distance=tuning.detection_distance,
    )
    return configuration_limit, velocity_limit, collision_limit


def _ms_since(started: float) -> float:
    return (time.perf_counter() - started) * 1e3
