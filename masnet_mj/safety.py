"""Reference shaping between the policy's targets and the PD law.

A :class:`ReferenceFilter` turns the targets of a tick into the reference the PD law tracks.
``safety.mode = "none"`` is :class:`PassThrough`: the reference is the target itself, at rest.
``safety.mode = "mink"`` is :class:`MinkSafety`: a differential-IK step with mink that keeps the
references collision-free, inside the arena and speed-limited.

The only module that imports mink.
"""

from __future__ import annotations

import abc
import math
import time
from collections.abc import Sequence
from typing import TYPE_CHECKING, NamedTuple

import mink
import numpy as np
import qpsolvers

from masnet_mj.exceptions import MasnetError

if TYPE_CHECKING:
    import mujoco

#: The QP solver mink hands its problem to; a dependency of the package.
SOLVER = "daqp"


class Reference(NamedTuple):
    """What the PD law tracks this tick.

    Attributes:
        positions: Reference positions r. Shape (n, 2) [m].
        velocities: Reference velocities dr/dt. Shape (n, 2) [m/s].
        failed: True when the filter could not solve and fell back to holding positions.
        solve_ms: Wall time of the filter for this tick [ms].
    """

    positions: np.ndarray
    velocities: np.ndarray
    failed: bool
    solve_ms: float


class ReferenceFilter(abc.ABC):
    """Base of the reference filters: one method to implement."""

    @abc.abstractmethod
    def filter(
        self, positions: np.ndarray, velocities: np.ndarray, targets: np.ndarray, gains: np.ndarray
    ) -> Reference:
        """Shape this tick's reference.

        Args:
            positions: Robot positions p. Shape (n, 2) [m].
            velocities: Robot velocities. Shape (n, 2) [m/s].
            targets: The policy's targets. Shape (n, 2) [m].
            gains: The policy's factor on kp per robot (1 for CVT). Shape (n,).
        """


class PassThrough(ReferenceFilter):
    """No shaping: the PD law tracks the target itself, with zero reference velocity."""

    def filter(
        self, positions: np.ndarray, velocities: np.ndarray, targets: np.ndarray, gains: np.ndarray
    ) -> Reference:
        return Reference(
            positions=targets, velocities=np.zeros_like(targets), failed=False, solve_ms=0.0
        )


def _hold(positions: np.ndarray, solve_ms: float) -> Reference:
    """The fallback reference: every robot holds where it is, at rest (``failed=True``).

    The PD law then brakes each robot to a stop, which is safe whatever made the solve fail.
    """
    return Reference(
        positions=positions.copy(),
        velocities=np.zeros_like(positions),
        failed=True,
        solve_ms=solve_ms,
    )


class _ActivePairs(mink.Limit):
    """A collision limit with the rows of out-of-range pairs removed.

    mink's CollisionAvoidanceLimit writes one row per candidate pair, with an infinite bound for
    every pair farther apart than its detection distance (its broadphase has already skipped
    their narrow phase). With n robots that is n (n - 1) / 2 rows, nearly all inactive, which the
    dense QP solver would carry through every iteration; only the finite rows reach the QP.
    (Building a new limit each tick from the pairs in range gives the same rows, but its
    per-pair set-up in Python costs more than it saves: measured 1.9 ms against 1.2 ms per solve
    for 12 packed robots.)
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
    dt; the reference is r = p + v dt with reference velocity v.

    How the limits are tuned is derived from the PD law that tracks the reference, so that the
    layer needs no further keys (see :meth:`approach_fraction`, :attr:`approach_rate` and
    :attr:`detection_distance`).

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
    ) -> None:
        if SOLVER not in qpsolvers.available_solvers:
            raise MasnetError(
                f"safety.mode = 'mink' needs the QP solver {SOLVER!r}. "
                f"Available: {', '.join(qpsolvers.available_solvers) or 'none'}"
            )
        if kd <= 0:
            raise MasnetError("safety.mode = 'mink' needs control.kd > 0")
        self.qpos_adr = np.asarray(qpos_adr)
        self.dof_adr = np.asarray(dof_adr)
        self.dt = control_period
        self.kp, self.kd = kp, kd
        n = len(self.qpos_adr)

        # Tuning, derived from the PD law instead of exposed as keys. Let s be what is left of a
        # gap (hull to hull, or a robot to its joint limit) beyond min_distance. If the reference
        # lets s close at speed lam * s, the PD law (which follows the reference velocity through
        # kd, and r - p = v dt through kp times a policy gain of at most 1) closes it as
        #     s'' + kd s' + (kd + kp dt) lam s = 0,
        # overdamped (s never overshoots 0) for lam <= kd^2 / (4 (kd + kp dt)). Half of that
        # leaves room for the zero-order hold of the reference and for a robot held back by two
        # pairs at once.
        stiffness = kd + kp * control_period
        rate = kd**2 / (8.0 * stiffness)
        #: Rate [1/s] at which a reference may close what is left of a gap: speed toward another
        #: hull <= rate * (gap - min_distance), toward a wall <= rate * (room left).
        self.approach_rate = rate
        # mink writes every limit on the displacement dq = v dt. ConfigurationLimit bounds it by
        # gain * (room left), so its gain is rate * dt. CollisionAvoidanceLimit (mink 1.3) bounds
        # it by gain * (gap - min_distance) / dt, a velocity bound of gain * (...) / dt^2, so its
        # gain is rate * dt^2 (test_closing_speed_of_a_pair_is_bounded_by_its_gap pins this).
        self._configuration_gain = min(1.0, rate * control_period)
        self._collision_gain = min(1.0, rate * control_period**2)
        # A pair that comes into range already closing at w still stops short iff
        # w <= |r_fast| s, with r_fast the fast root of the equation above. Two robots close at
        # most at 2 sqrt(2) max_speed (head on, each at max_speed on both axes), so pairs farther
        # apart than this cannot bind and are left out of the QP.
        r_fast = 0.5 * (kd + math.sqrt(max(0.0, kd**2 - 4.0 * stiffness * rate)))
        closing = 2.0 * math.sqrt(2.0) * max_speed
        #: Gap between hull surfaces [m] within which a pair's constraint enters the QP.
        self.detection_distance = min_distance + closing / r_fast

        self.configuration = mink.Configuration(model)
        self._q = self.configuration.data.qpos.copy()
        self._site_ids = [model.site(name).id for name in sites]
        self.tasks = [
            mink.FrameTask(name, "site", position_cost=1.0, orientation_cost=0.0) for name in sites
        ]
        # Walls: mink drops every collision pair with a body welded to the world (the walls are
        # worldbody geoms), so walls are not collision pairs here. They are kept by the slide-joint
        # ranges, which are the arena shrunk by the hull radius: ConfigurationLimit keeps the
        # reference inside them, and MuJoCo's joint limits keep the robots there.
        joint_names = [model.joint(int(j)).name for j in model.dof_jntid[self.dof_adr.ravel()]]
        self.limits: list[mink.Limit] = [
            mink.ConfigurationLimit(model, gain=self._configuration_gain),
            mink.VelocityLimit(model, dict.fromkeys(joint_names, max_speed)),
        ]
        if n > 1:
            hulls = [int(g) for g in hull_geoms]
            collision = mink.CollisionAvoidanceLimit(
                model,
                [(hulls, hulls)],
                gain=self._collision_gain,
                minimum_distance_from_collisions=min_distance,
                collision_detection_distance=self.detection_distance,
            )
            self.limits.append(_ActivePairs(collision))

    def approach_fraction(self, gains: np.ndarray) -> np.ndarray:
        """mink's task gain alpha per robot: the fraction of the error closed per period.

        With alpha = kp g dt / (kd + kp g dt) the reference velocity is
        v = kp g (target - p) / (kd + kp g dt), and the PD law tracking r = p + v dt, v gives
        u = kp g (r - p) + kd (v - p') = kp g (target - p) - kd p', exactly eq. 8 toward the
        target. So while no limit binds the layer is transparent, and the policy's gain g (the
        gentler encroach gain) acts as it does without safety.

        Args:
            gains: The policy's factor g on kp per robot. Shape (n,).

        Returns:
            alpha in (0, 1). Shape (n,).
        """
        step = self.kp * np.asarray(gains, dtype=float) * self.dt
        return step / (self.kd + step)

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
        try:
            v = self._solve(positions, targets, gains)
        except (mink.MinkError, qpsolvers.QPError, ValueError, np.linalg.LinAlgError):
            return _hold(positions, _ms_since(started))
        if not np.all(np.isfinite(v)):
            return _hold(positions, _ms_since(started))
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
        v = mink.solve_ik(configuration, self.tasks, self.dt, SOLVER, limits=self.limits)
        return v[self.dof_adr]


def _ms_since(started: float) -> float:
    return (time.perf_counter() - started) * 1e3
