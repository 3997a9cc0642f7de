"""The mink safety layer: one differential-IK step per tick keeps the references collision-free,
inside the arena and speed-limited.

It builds the scene's problem and its solvers (:mod:`~masnet_mj.safety.solver`), and hands
each tick to the one :func:`~masnet_mj.safety.solver.choose` picks. With
:mod:`~masnet_mj.safety.whole_scene`, :mod:`~masnet_mj.safety.closed_form`,
:mod:`~masnet_mj.safety.ik_problem` and :mod:`~masnet_mj.safety.row_limit`, the only modules
that import mink (the grouped and split solvers and their QPs do not).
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
from masnet_mj.safety.base import Reference, ReferenceFilter
from masnet_mj.safety.closed_form import SeparableStep
from masnet_mj.safety.grouped import GroupedSolver
from masnet_mj.safety.ik_problem import SOLVER, IkProblem
from masnet_mj.safety.row_limit import HullPairsLimit
from masnet_mj.safety.solver import SOLVER_CHOICES, SafetyProblem, SafetySolver, choose
from masnet_mj.safety.split import SplitSolver
from masnet_mj.safety.tuning import derive_tuning
from masnet_mj.safety.whole_scene import ClosedFormFirst, WholeSceneQp

if TYPE_CHECKING:
    from masnet_mj.world import World

#: The solvers that need the whole scene's collision limit.
WHOLE_SCENE = ("qp", "closed-form")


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

    How the QP is solved: by one of the solvers of :mod:`~masnet_mj.safety.solver`, which
    :func:`~masnet_mj.safety.solver.choose` picks each tick (``solver="auto"``: the closed form
    with the whole-scene QP behind it up to 50 robots, the grouped QPs above; the split solver
    under ``coupling="split"``; the grouped QPs at any size while some robot coasts). The
    whole-scene QP holds every robot when it fails; the grouped QPs only the robots of the
    group that failed (its neighbours are then checked against a robot at rest, and join the
    group, held too, if a row with it binds). The grouped loop is in
    :mod:`~masnet_mj.safety.grouped`, and why it finds the whole-scene optimum in
    :mod:`~masnet_mj.safety.groups`.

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
        solver: ``"auto"``, or the solver every tick takes: ``"qp"`` (the reference),
            ``"closed-form"`` or ``"grouped"`` (the same optimum; see
            :mod:`~masnet_mj.safety.solver`). A scene whose robots are not copies of
            models/robot.xml has only ``"qp"``, and a tick with coasting robots takes
            ``"grouped"``, whatever is asked.
        coupling: ``"joint"`` (the QP's optimum) or ``"split"`` (the split solver).

    Raises:
        MasnetError: If the QP solver is not installed, kd is not positive, or the coupling is
            split on a scene without the closed form.
        ValueError: If ``solver`` is none of :data:`~masnet_mj.safety.solver.SOLVER_CHOICES`.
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
        solver: str = "auto",
        coupling: str = "joint",
    ) -> None:
        if SOLVER not in qpsolvers.available_solvers:
            raise MasnetError(
                f"safety.mode = 'mink' needs the QP solver {SOLVER!r}. "
                f"Available: {', '.join(qpsolvers.available_solvers) or 'none'}"
            )
        if solver not in SOLVER_CHOICES:
            raise ValueError(f"unknown safety solver {solver!r}; choose from {SOLVER_CHOICES}")
        #: The limits' gains, derived from the PD law.
        self.tuning = derive_tuning(
            kp=kp, kd=kd, dt=control_period, max_speed=max_speed, min_distance=min_distance
        )
        self.qpos_adr = np.asarray(qpos_adr)
        self.dof_adr = np.asarray(dof_adr)
        self._model = model
        #: The whole-scene problem; its collision limit is added when a whole-scene solver may
        #: run (see :attr:`solver`).
        self.scene = IkProblem(
            model,
            self.qpos_adr,
            self.dof_adr,
            sites,
            hull_geoms,
            self.tuning,
            collision=False,
        )
        self.scene.configuration.update(self.scene.q)
        self._hull_radius = model.geom_size[np.asarray(hull_geoms, dtype=int), 0].copy()
        self._hull_geoms = np.asarray(hull_geoms, dtype=np.intp)
        # Robots removed from the scene by a fault, and those that coast (None: none; drive()).
        self._removed = np.zeros(len(self.qpos_adr), dtype=bool)
        self._coasting: np.ndarray | None = None
        #: The whole-scene QP's collision rows (built with it; see :attr:`solver`).
        self.collision = HullPairsLimit(model, self._hull_geoms, self.tuning)
        self.collision.removed = self._removed  # the same array: remove() and reset()
        #: "joint" (the optimum of mink's QP) or "split" (:mod:`~masnet_mj.safety.split`).
        self.coupling = coupling
        self._requested = solver
        n = len(self.qpos_adr)
        first = choose(solver, n_robots=n, coupling=coupling, coasting=False, closed_form=True)
        if first in WHOLE_SCENE:
            self._add_collision_limit()
        self._build_solvers()
        self.coupling = _checked_coupling(coupling, self._separable is not None)
        self.solver = solver  # builds the collision limit if the scene turned out to need it
        #: Ticks solved by the closed form alone, and ticks that needed a QP (whole scene, at
        #: least one group, or the split's QPs), since construction.
        self.fast_solves = self.qp_solves = 0

    @property
    def solver(self) -> str:
        """What the layer was asked for: ``"auto"`` or a solver's name (see the constructor).

        Setting it to a whole-scene solver on a layer built without the whole-scene QP's
        collision limit builds it (and the closed form's pairs from it) first.
        """
        return self._requested

    @solver.setter
    def solver(self, value: str) -> None:
        if value not in SOLVER_CHOICES:
            raise ValueError(f"unknown safety solver {value!r}; choose from {SOLVER_CHOICES}")
        self._requested = value
        whole_scene = self.solver_for_tick(coasting=False) in WHOLE_SCENE
        if whole_scene and self.scene.built_limits[2] is None and len(self.qpos_adr) > 1:
            self._add_collision_limit()
            self._build_solvers()
            self._drop_pairs()

    def solver_for_tick(self, coasting: bool | None = None) -> str:
        """The name of the solver the next tick takes (:func:`~masnet_mj.safety.solver.choose`),
        or would take with or without coasting robots (``coasting``; None: as driven now)."""
        return choose(
            self._requested,
            n_robots=len(self.qpos_adr),
            coupling=self.coupling,
            coasting=self._coasting is not None if coasting is None else coasting,
            closed_form=self._separable is not None,
        )

    def _add_collision_limit(self) -> None:
        """The whole-scene QP's collision limit (for two robots or more)."""
        if len(self.qpos_adr) > 1:
            self.scene.set_collision_limit(self.collision)

    def _build_solvers(self) -> None:
        """The closed form over the scene's tasks and limits (its pairs are the collision
        limit's, none without it), and every solver the scene has, by name."""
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
        #: Every solver the scene has, by name (:mod:`~masnet_mj.safety.solver`).
        self.solvers: dict[str, SafetySolver] = {"qp": WholeSceneQp(self.scene, self.tuning)}
        if separable is not None:
            grouped = GroupedSolver(separable, self._hull_radius, self.tuning)
            self.solvers["closed-form"] = ClosedFormFirst(self.scene, self.tuning, separable)
            self.solvers["grouped"] = grouped
            self.solvers["split"] = SplitSolver(grouped)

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
        solver: str = "auto",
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
            solver=solver,
            coupling=coupling,
        )

    @property
    def grouped_solver(self) -> GroupedSolver | None:
        """The grouped solver (None on a scene without the closed form)."""
        solver = self.solvers.get("grouped")
        return solver if isinstance(solver, GroupedSolver) else None

    @property
    def split_solver(self) -> SplitSolver | None:
        """The split solver (None on a scene without the closed form)."""
        solver = self.solvers.get("split")
        return solver if isinstance(solver, SplitSolver) else None

    @property
    def group_solves(self) -> int:
        """Group QPs solved since construction (or since the solvers were rebuilt)."""
        grouped = self.grouped_solver
        return 0 if grouped is None else grouped.group_solves

    @property
    def largest_group(self) -> int:
        """The largest group solved since then (robots)."""
        grouped = self.grouped_solver
        return 0 if grouped is None else grouped.largest_group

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
        """A new run: no pair's rows are dropped, every robot is driven, and no solver keeps
        what earlier ticks left."""
        self._removed[:] = False
        self._coasting = None
        self._drop_pairs()
        for solver in self.solvers.values():
            solver.reset()

    def drive(self, driven: np.ndarray) -> None:
        """See :meth:`ReferenceFilter.drive`. A coasting robot's step is its velocity times the
        control period, given to the QP as both its bounds (the grouped solver, whatever the
        robot count; one coasting robot with another has no row, nobody steering them). A
        scene without the closed form (no grouped solver) steers them as driven."""
        coasting = ~np.asarray(driven, dtype=bool)
        self._coasting = coasting if coasting.any() else None

    def remove(self, robot: int) -> None:
        """Drop every collision row with robot ``robot``, in every solver: a robot removed from
        the scene is no obstacle to keep clear of."""
        self._removed[robot] = True
        self._drop_pairs()

    def _drop_pairs(self) -> None:
        # (The collision limit and the grouped solvers read self._removed themselves.)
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
        """One IK step, by the solver :meth:`solver_for_tick` names; the robots it could not
        solve for hold their positions this tick (every robot, for the whole-scene QP).

        Args:
            positions: Robot positions p. Shape (n, 2) [m].
            velocities: Robot velocities, shape (n, 2) [m/s]: read only for the robots that
                coast (:meth:`drive`), whose step is velocity times the period; mink works on
                positions and the PD law damps velocities.
            targets: The policy's targets. Shape (n, 2) [m].
            gains: The policy's factor on kp per robot. Shape (n,).
        """
        started = time.perf_counter()
        name = self.solver_for_tick()
        coasting = self._coasting if name not in WHOLE_SCENE else None
        coast = None if coasting is None else velocities * self.dt
        solution = self.solvers[name].solve(
            SafetyProblem(positions, targets, gains, self._removed, coasting, coast)
        )
        if solution.solved_qp:
            self.qp_solves += 1
        else:
            self.fast_solves += 1
        v = solution.velocities
        return Reference(
            positions=positions + v * self.dt,
            velocities=v,
            failed=bool(solution.held.any()),
            solve_ms=_ms_since(started),
            closest=solution.closest,
        )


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
