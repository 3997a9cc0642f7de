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
#: solve_ik's Levenberg-Marquardt damping on every dof (mink's default, passed explicitly
#: because the closed form of :class:`_SeparableStep` depends on it).
DAMPING = 1e-12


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


class _SeparableStep:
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

    The rows are mink 1.3's for sphere hulls (CollisionAvoidanceLimit with mj_geomDistance):
    for a pair (a, b) at centre distance d_c, gap d = d_c - r_a - r_b < detection distance and
    unit normal n from a to b, n . (dq_a - dq_b) <= gain (d - min_distance) / dt, or <= 0 once
    d <= min_distance. Pairs out of range have no row.
    """

    #: A pair counts as in range up to this far beyond the detection distance [m], and a row as
    #: satisfied only with this much to spare [m of dq]: far above the rounding of the two
    #: computations (1e-16), so that the closed form is never taken where mink's own rows would
    #: disagree with it. Near-ties fall back to the QP, which gives the same answer anyway.
    RANGE_SLACK = 1e-9
    ROW_SLACK = 1e-12

    def __init__(
        self,
        qpos_adr: np.ndarray,
        site_offset: np.ndarray,
        weight: np.ndarray,
        lower: np.ndarray,
        upper: np.ndarray,
        step_limit: np.ndarray,
        configuration_gain: float,
        pairs: np.ndarray,
        radius_sum: np.ndarray,
        collision_gain: float,
        min_distance: float,
        detection_distance: float,
        dt: float,
    ) -> None:
        self.qpos_adr = qpos_adr
        self.site_offset = site_offset
        self.task_scale = weight / (weight + DAMPING)
        self.lower, self.upper = lower, upper
        self.step_limit = step_limit
        self.configuration_gain = configuration_gain
        self.first, self.second = pairs[:, 0], pairs[:, 1]
        self.radius_sum = radius_sum
        self.collision_gain = collision_gain
        self.min_distance = min_distance
        self.detection_distance = detection_distance
        self.dt = dt
        # Folded constants of solve().
        self.lowest_step = -step_limit
        self.lower_scaled = configuration_gain * lower
        self.upper_scaled = configuration_gain * upper
        self.row_scale = collision_gain / dt
        self.near_centre_distance = radius_sum + detection_distance + self.RANGE_SLACK

    @classmethod
    def build(
        cls, layer: MinkSafety, model: mujoco.MjModel, hull_geoms: np.ndarray, min_distance: float
    ) -> _SeparableStep | None:
        """The closed form of this layer's QP, or None when the scene is not of that shape.

        It applies when every joint of the model is a slide joint (so Jacobians and orientations
        do not depend on q), each robot's two joints are all the dofs it moves, its centre site's
        translation Jacobian is the identity on them and its frame is aligned with the world
        (mink's task Jacobian is in the site frame), the tasks have no LM damping, and the
        hulls are spheres.
        """
        import mujoco

        n = len(layer.qpos_adr)
        dofs = layer.dof_adr
        slide = mujoco.mjtJoint.mjJNT_SLIDE
        if model.nv != 2 * n or not np.all(model.jnt_type == slide):
            return None
        if any(task.lm_damping != 0.0 for task in layer.tasks):
            return None
        data = layer.configuration.data
        layer.configuration.update(layer._q)
        jacp = np.empty((3, model.nv))
        for i, site in enumerate(layer._site_ids):
            mujoco.mj_jacSite(model, data, jacp, None, site)
            expected = np.zeros((3, model.nv))
            expected[0, dofs[i, 0]] = expected[1, dofs[i, 1]] = 1.0
            if not np.array_equal(jacp, expected):
                return None
            if not np.allclose(data.site_xmat[site], np.eye(3).ravel(), rtol=0.0, atol=1e-15):
                return None
        hulls = np.asarray(hull_geoms, dtype=int)
        if not np.all(model.geom_type[hulls] == mujoco.mjtGeom.mjGEOM_SPHERE):
            return None

        q = data.qpos[layer.qpos_adr]
        site_offset = data.site_xpos[layer._site_ids, :2] - q
        # mj_geomDistance measures between hull centres in 3-D; with every hull at the same
        # offset from its robot's (q, 0), that is the distance between the positions.
        hull_centre_offset = data.geom_xpos[hulls].copy()
        hull_centre_offset[:, :2] -= q
        if not np.all(hull_centre_offset == hull_centre_offset[0]):
            return None
        costs = np.array([task.cost[:2] for task in layer.tasks])
        configuration_limit, velocity_limit = layer.limits[0], layer.limits[1]
        assert isinstance(configuration_limit, mink.ConfigurationLimit)
        assert isinstance(velocity_limit, mink.VelocityLimit)
        lower = configuration_limit.lower[layer.qpos_adr]
        upper = configuration_limit.upper[layer.qpos_adr]
        step_limit = np.full(model.nv, np.inf)
        step_limit[velocity_limit.indices] = velocity_limit.limit * layer.dt
        if n > 1:
            collision_limit = layer.limits[2]
            assert isinstance(collision_limit, _ActivePairs)
            collision = collision_limit.limit
            robot_of_geom = {int(g): i for i, g in enumerate(hulls)}
            # mink's own pair list, in its (lower geom id, higher geom id) order, so that the
            # rows are its rows; a pair with a non-hull geom would have rows this does not know.
            if any(
                a not in robot_of_geom or b not in robot_of_geom for a, b in collision.geom_id_pairs
            ):
                return None
            pairs = np.array(
                [(robot_of_geom[a], robot_of_geom[b]) for a, b in collision.geom_id_pairs],
                dtype=int,
            ).reshape(-1, 2)
            radius = model.geom_size[hulls, 0]
            radius_sum = radius[pairs[:, 0]] + radius[pairs[:, 1]]
            collision_gain = collision.gain
            detection_distance = collision.collision_detection_distance
            relaxation = collision.bound_relaxation
            if relaxation != 0.0 or collision.minimum_distance_from_collisions != min_distance:
                return None
        else:
            pairs = np.zeros((0, 2), dtype=int)
            radius_sum = np.zeros(0)
            collision_gain, detection_distance = 1.0, 0.0
        return cls(
            qpos_adr=layer.qpos_adr,
            site_offset=site_offset,
            weight=costs**2,
            lower=lower,
            upper=upper,
            step_limit=step_limit[dofs],
            configuration_gain=configuration_limit.gain,
            pairs=pairs,
            radius_sum=radius_sum,
            collision_gain=collision_gain,
            min_distance=min_distance,
            detection_distance=detection_distance,
            dt=layer.dt,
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
        # About 25 numpy calls on (n, 2) arrays, each costing its call overhead more than its
        # arithmetic: constants are folded in __init__ and pair rows are formed only in range.
        step = self.task_scale * alpha[:, None] * (targets - positions - self.site_offset)
        if not np.isfinite(step).all():
            return None
        scaled = self.configuration_gain * positions
        lo = np.maximum(self.lowest_step, self.lower_scaled - scaled)
        hi = np.minimum(self.step_limit, self.upper_scaled - scaled)
        # An empty box (a robot pushed beyond its joint range) makes the QP infeasible: mink
        # reports that itself.
        if (lo > hi).any():
            return None
        step = np.clip(step, lo, hi)
        if len(self.first):
            offset = positions[self.second] - positions[self.first]
            centre_distance = np.sqrt(np.einsum("ij,ij->i", offset, offset))
            near = np.flatnonzero(centre_distance < self.near_centre_distance)
            if near.size:
                centre_distance = centre_distance[near]
                gap = centre_distance - self.radius_sum[near]
                # Touching or overlapping hulls: mink's normal flips or is undefined there.
                if (gap <= 0.0).any():
                    return None
                relative = step[self.first[near]] - step[self.second[near]]
                closing = np.einsum("ij,ij->i", offset[near], relative) / centre_distance
                # gain (gap - min_distance) / dt beyond min_distance, 0 within it.
                room = np.maximum(self.row_scale * (gap - self.min_distance), 0.0)
                if (closing > room - self.ROW_SLACK).any():
                    return None
        return step / self.dt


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
    :class:`_SeparableStep` gives that QP's solution in closed form and the QP is skipped.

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
        fast_path: Try the closed-form step of :class:`_SeparableStep` before the QP (same
            result; off only to measure or test the full solve).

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

        #: Whether :meth:`filter` tries the closed form before the QP; a scene it does not apply
        #: to (see :meth:`_SeparableStep.applies`) always takes the QP.
        self.fast_path = fast_path
        self._separable = _SeparableStep.build(self, model, hull_geoms, min_distance)
        #: Ticks solved by the closed form, and by mink's QP (the fast path's checks failed or
        #: it is off), since construction.
        self.fast_solves = 0
        self.qp_solves = 0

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
        v = mink.solve_ik(
            configuration, self.tasks, self.dt, SOLVER, damping=DAMPING, limits=self.limits
        )
        return v[self.dof_adr]


def _ms_since(started: float) -> float:
    return (time.perf_counter() - started) * 1e3
