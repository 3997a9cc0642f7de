"""The mink safety layer: one differential-IK step per tick keeps the references collision-free,
inside the arena and speed-limited.

With :mod:`masnet_mj.safety.closed_form` and :mod:`masnet_mj.safety.ik_problem`, the only
modules that import mink (the grouped path, :mod:`masnet_mj.safety.grouped` and its QPs,
:mod:`masnet_mj.safety.group_qp`, do not).
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import TYPE_CHECKING

import mink
import mujoco
import numpy as np
import qpsolvers

from masnet_mj.exceptions import MasnetError
from masnet_mj.naming import robot_prefix
from masnet_mj.safety.base import Reference, ReferenceFilter, hold
from masnet_mj.safety.closed_form import SeparableStep
from masnet_mj.safety.grouped import GroupedSolver
from masnet_mj.safety.ik_problem import SOLVER, IkProblem
from masnet_mj.safety.row_limit import HullPairsLimit
from masnet_mj.safety.split import SplitSolver
from masnet_mj.safety.tuning import derive_tuning

if TYPE_CHECKING:
    from masnet_mj.world import World

#: What a failed solve raises: mink's and the solver's errors, and numpy's on a bad problem.
SOLVE_ERRORS = (mink.MinkError, qpsolvers.QPError, ValueError, np.linalg.LinAlgError)


class MinkSafety(ReferenceFilter):
    """Collision-free, bounded, speed-limited references from one mink IK step per tick.

    Each robot has a :class:`mink.FrameTask` on its ``center`` site (position cost only; the
    robots have no orientation degree of freedom). The limits are a
    :class:`mink.ConfigurationLimit` (the slide-joint ranges, which are the arena shrunk by the
    hull radius), a :class:`mink.VelocityLimit` (``max_speed`` on each slide joint) and a
    collision limit over the robot-robot pairs of hulls in reach, which keeps ``min_distance``
    between hull surfaces (:class:`~masnet_mj.safety.row_limit.HullPairsLimit`: mink's rows,
    with the one change of :mod:`~masnet_mj.safety.rows`). The QP
    gives a velocity v over one control period dt; the reference is r = p + v dt with reference
    velocity v.

    How the QP is solved:

    - Whole scene (``grouped=False``, the reference): one :class:`mink.Configuration` holds the
      scene and one QP all robots. Where no collision row binds,
      :class:`~masnet_mj.safety.closed_form.SeparableStep` gives its solution in closed form
      and the QP is skipped. On any solver failure every robot holds its position.
    - Grouped (``grouped=True``): every robot first takes its own closed-form step; robots
      joined by a collision row that this does not meet are merged into groups, and each group
      is solved apart, with the same tasks and limits, until no row between two groups binds
      (:mod:`~masnet_mj.safety.groups` says why that is the whole-scene QP's optimum). A group's
      QP is mink's over a scene of just its robots, built in numpy from the closed form's arrays
      (which are read from mink's tasks and limits; its rows are :mod:`~masnet_mj.safety.rows`')
      and handed to daqp directly
      (:class:`~masnet_mj.safety.group_qp.GroupQp`; sparse above 50 robots). Since any
      partition is a valid start, a tick starts from groups remembered from the last ticks'
      tight rows, solved before any row between groups is checked: that keeps groups near the
      size of the optimum's active components (a packed start would otherwise merge every
      robot into one group); :mod:`~masnet_mj.safety.grouped` has the loop. Only pairs within
      reach (a cKDTree query) are looked at, so the cost grows with the robots and the groups,
      not with their square. A solver failure holds only the robots of the group that failed
      (its neighbours are then checked against a robot at rest, and join the group, held too,
      if a row with it binds).

    - Split (``coupling="split"``, any robot count, where the grouped path is): each robot
      solves its own QP of two dofs with a share of each pair's row, the two shares of a row
      summing to it (:mod:`~masnet_mj.safety.split`): safe like the joint QP, cost about
      linear in the robots, but more cautious than its optimum.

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
        fast_path: Try the closed-form step before the whole-scene QP (same result; off only to
            measure or test the full solve). Ignored when grouped.
        grouped: Solve per group of interacting robots; a scene the closed form does not apply
            to (see :meth:`SeparableStep.build`), or whose robots are not copies of
            models/robot.xml, always takes the whole-scene QP.
        coupling: ``"joint"`` (the QP's optimum, whole-scene or grouped) or ``"split"``.

    Raises:
        MasnetError: If the QP solver is not installed, kd is not positive, or the coupling is
            split on a scene without the closed form.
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
        grouped: bool = False,
        coupling: str = "joint",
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
        self._model = model
        #: The whole-scene problem; its collision limit is added when the whole-scene QP may
        #: run (see :attr:`grouped`).
        self.scene = IkProblem(
            model,
            self.qpos_adr,
            self.dof_adr,
            sites,
            hull_geoms,
            self.tuning,
            collision=False,
        )
        #: Whether :meth:`filter` tries the closed form before the whole-scene QP.
        self.fast_path = fast_path
        self.scene.configuration.update(self.scene.q)
        self._hull_radius = model.geom_size[np.asarray(hull_geoms, dtype=int), 0].copy()
        self._hull_geoms = np.asarray(hull_geoms, dtype=np.intp)
        # Robots removed from the scene by a fault, and those that coast (None: none; drive()).
        self._removed = np.zeros(len(self.qpos_adr), dtype=bool)
        self._coasting: np.ndarray | None = None
        #: The whole-scene QP's collision rows (built with it; see :attr:`grouped`).
        self.collision = HullPairsLimit(model, self._hull_geoms, self.tuning)
        self.collision.removed = self._removed  # the same array: remove() and reset()
        if not grouped:
            self._add_collision_limit()
        self._build_closed_form()
        #: "joint" (the optimum of mink's QP) or "split" (:mod:`~masnet_mj.safety.split`).
        self.coupling = _checked_coupling(coupling, self._groups is not None)
        self._grouped = False
        self.grouped = grouped or coupling == "split"
        #: Ticks solved by the closed form alone, and ticks that needed mink's QP (whole scene,
        #: at least one group, or the split's QPs), since construction.
        self.fast_solves = self.qp_solves = 0

    @property
    def grouped(self) -> bool:
        """Whether :meth:`filter` solves per group (possible only where the closed form is).

        Setting it off on a layer built grouped builds the whole-scene QP's collision limit
        (and the closed form's pairs from it) first.
        """
        return self._grouped

    @grouped.setter
    def grouped(self, value: bool) -> None:
        self._grouped = value and self._groups is not None
        if not self._grouped and self.scene.built_limits[2] is None and len(self.qpos_adr) > 1:
            self._add_collision_limit()
            self._build_closed_form()
            self._drop_pairs()

    def _add_collision_limit(self) -> None:
        """The whole-scene QP's collision limit (for two robots or more)."""
        if len(self.qpos_adr) > 1:
            self.scene.set_collision_limit(self.collision)

    def _build_closed_form(self) -> None:
        """The closed form over the scene's tasks and limits (its pairs are the collision
        limit's, none without it), and the grouped path built from its arrays."""
        self._separable = SeparableStep.build(
            self._model,
            self.scene.configuration.data,
            qpos_adr=self.qpos_adr,
            dof_adr=self.dof_adr,
            site_ids=self.scene.site_ids,
            hull_geoms=self._hull_geoms,
            tasks=self.scene.tasks,
            limits=self.scene.built_limits,
            tuning=self.tuning,
        )
        separable = self._separable
        # The closed form's own pairs, all (a fault's removal drops some, reset restores).
        self._all_pairs = (
            None if separable is None else (separable.first, separable.second, separable.radius_sum)
        )
        self._groups = (
            None if separable is None else GroupedSolver(separable, self._hull_radius, self.tuning)
        )
        self._split = None if self._groups is None else SplitSolver(self._groups)

    @classmethod
    def for_world(
        cls,
        world: World,
        *,
        control_period: float,
        max_speed: float,
        min_distance: float,
        kp: float,
        kd: float,
        fast_path: bool = True,
        grouped: bool = False,
        coupling: str = "joint",
    ) -> MinkSafety:
        """The layer over a built world's robots (each tracked at its ``center`` site); the
        keyword arguments are the constructor's."""
        return cls(
            world.model,
            world.qpos_adr,
            world.dof_adr,
            [f"{robot_prefix(i)}center" for i in range(world.n_robots)],
            world.hull_geom_ids,
            control_period=control_period,
            max_speed=max_speed,
            min_distance=min_distance,
            kp=kp,
            kd=kd,
            fast_path=fast_path,
            grouped=grouped,
            coupling=coupling,
        )

    @property
    def group_solves(self) -> int:
        """Group QPs solved since construction (or since grouping was set off)."""
        return 0 if self._groups is None else self._groups.group_solves

    @property
    def largest_group(self) -> int:
        """The largest group solved since then (robots)."""
        return 0 if self._groups is None else self._groups.largest_group

    @property
    def configuration(self) -> mink.Configuration:
        """The whole scene's configuration."""
        return self.scene.configuration

    @property
    def tasks(self) -> list[mink.FrameTask]:
        """The whole scene's tasks, in robot order."""
        return self.scene.tasks

    @property
    def limits(self) -> list[mink.Limit]:
        """The whole scene's limits, as handed to the QP."""
        return self.scene.limits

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

    def reset(self) -> None:
        """Every robot takes part again: no pair's rows are dropped, every robot is driven."""
        self._removed[:] = False
        self._coasting = None
        self._drop_pairs()
        if self._split is not None:
            self._split.reset()

    def drive(self, driven: np.ndarray) -> None:
        """See :meth:`ReferenceFilter.drive`. A coasting robot's step is its velocity times the
        control period, given to the QP as both its bounds (the grouped path, whatever the
        robot count; one coasting robot with another has no row, nobody steering them). A
        scene without the closed form (no grouped path) steers them as driven."""
        coasting = ~np.asarray(driven, dtype=bool)
        self._coasting = coasting if coasting.any() else None

    def remove(self, robot: int) -> None:
        """Drop every collision row with robot ``robot``, in the whole-scene QP, the closed
        form and the groups: a robot removed from the scene is no obstacle to keep clear of."""
        self._removed[robot] = True
        self._drop_pairs()

    def _drop_pairs(self) -> None:
        # (The collision limit reads self._removed itself.)
        if self._separable is not None and self._all_pairs is not None:
            first, second, radius_sum = self._all_pairs
            kept = ~(self._removed[first] | self._removed[second])
            self._separable.first, self._separable.second = first[kept], second[kept]
            self._separable.radius_sum = radius_sum[kept]

    def approach_fraction(self, gains: np.ndarray) -> np.ndarray:
        """mink's task gain per robot; see :meth:`Tuning.approach_fraction`. Shape (n,)."""
        return self.tuning.approach_fraction(gains)

    def filter(
        self, positions: np.ndarray, velocities: np.ndarray, targets: np.ndarray, gains: np.ndarray
    ) -> Reference:
        """One IK step; on a solver failure the robots of the failed problem hold their
        positions this tick (every robot, for the whole-scene QP).

        Args:
            positions: Robot positions p. Shape (n, 2) [m].
            velocities: Robot velocities, shape (n, 2) [m/s]: read only for the robots that
                coast (:meth:`drive`), whose step is velocity times the period; mink works on
                positions and the PD law damps velocities.
            targets: The policy's targets. Shape (n, 2) [m].
            gains: The policy's factor on kp per robot. Shape (n,).
        """
        started = time.perf_counter()
        # Coasting robots' steps (drive()): given to the group QPs, at any robot count.
        coasting = self._coasting is not None and self._groups is not None
        if self.grouped or coasting:
            coast = velocities * self.dt if coasting else None
            v, held = self._solve_grouped(positions, targets, self.approach_fraction(gains), coast)
            v[held] = 0.0
            return Reference(
                positions=positions + v * self.dt,
                velocities=v,
                failed=bool(held.any()),
                solve_ms=_ms_since(started),
            )
        closest = None
        if self.fast_path and self._separable is not None:
            # alpha = approach_fraction(gains), kept while the gains stay the same.
            fast = self._separable.solve_gains(positions, targets, gains)
            # Reference.closest: what the closed form measured of these positions, if it did.
            measured = self._separable.closest
            closest = None if measured is None else measured[1]
            if fast is not None:
                self.fast_solves += 1
                return Reference(
                    positions=positions + fast * self.dt,
                    velocities=fast,
                    failed=False,
                    solve_ms=_ms_since(started),
                    closest=closest,
                )
        self.qp_solves += 1
        try:
            v = self.scene.solve(positions, targets, self.approach_fraction(gains))
        except SOLVE_ERRORS:
            return hold(positions, _ms_since(started))._replace(closest=closest)
        if not np.all(np.isfinite(v)):
            return hold(positions, _ms_since(started))._replace(closest=closest)
        return Reference(
            positions=positions + v * self.dt,
            velocities=v,
            failed=False,
            solve_ms=_ms_since(started),
            closest=closest,
        )

    def _solve_grouped(
        self,
        positions: np.ndarray,
        targets: np.ndarray,
        alpha: np.ndarray,
        coast: np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Velocity per robot, shape (n, 2) [m/s], and which robots' groups failed, shape (n,)
        bool; see :mod:`~masnet_mj.safety.grouped`. ``coast``: the coasting robots' steps,
        shape (n, 2) [m], or None."""
        assert self._groups is not None and self._split is not None
        solves = (self._groups.group_solves, self._split.rounds)
        coasting = None if coast is None else self._coasting
        solver = self._split if self.coupling == "split" else self._groups
        v, held = solver.solve(positions, targets, alpha, self._removed, coasting, coast)
        if solves == (self._groups.group_solves, self._split.rounds):
            self.fast_solves += 1
        else:
            self.qp_solves += 1
        return v, held


def _checked_coupling(coupling: str, closed_form: bool) -> str:
    """``coupling``, if the scene allows it: split needs the closed form's scene."""
    if coupling == "split" and not closed_form:
        raise MasnetError(
            "safety.coupling = 'split' needs robots that are copies of models/robot.xml "
            "(two slide joints, a sphere hull)"
        )
    return coupling


def _ms_since(started: float) -> float:
    return (time.perf_counter() - started) * 1e3
