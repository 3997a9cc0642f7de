"""One interface in front of every way the safety layer's QP is solved, and the one place that
chooses among them.

A tick's problem (:class:`SafetyProblem`: the robots' positions, the policy's targets and gains,
who was removed and who coasts) goes to a :class:`SafetySolver`, which returns a
:class:`Solution` (a velocity per robot and which robots it could not solve for, held). The
solvers, all behind :class:`~masnet_mj.safety.mink_layer.MinkSafety`:

- ``"qp"``: mink's QP over the whole scene, every tick
  (:class:`~masnet_mj.safety.whole_scene.WholeSceneSolver`). The reference.
- ``"closed-form"``: the same QP, skipped where no collision row binds, since its solution is
  then the closed form's (:class:`~masnet_mj.safety.closed_form.SeparableStep`). The optimum.
- ``"grouped"``: one QP per group of interacting robots, until no row between two groups binds
  (:class:`~masnet_mj.safety.grouped.GroupedSolver`). The optimum.
- ``"split"``: each robot's own planar QP with a share of each pair's row
  (:class:`~masnet_mj.safety.split.SplitSolver`; ``safety.coupling = "split"``). Safe, more
  cautious than the optimum.

The first three give mink's optimum (parity: tests/test_safety_closed_form.py,
tests/test_safety_groups.py); which of them runs is :func:`choose`'s decision, by scene size
from :data:`~masnet_mj.accelerators.GROUPED_SAFETY_ABOVE`, unless a caller asks for one.

Plain numpy: neither mujoco nor mink is imported here.
"""

from __future__ import annotations

import abc
from typing import ClassVar, NamedTuple

import numpy as np

from masnet_mj.accelerators import GROUPED_SAFETY_ABOVE

#: What a caller may ask :class:`~masnet_mj.safety.mink_layer.MinkSafety` for: ``"auto"``
#: (:func:`choose` decides) or a solver's name.
SOLVER_CHOICES = ("auto", "qp", "closed-form", "grouped")


class SafetyProblem(NamedTuple):
    """One tick's safety problem.

    Attributes:
        positions: Robot positions p. Shape (n, 2) [m].
        targets: The policy's targets. Shape (n, 2) [m].
        gains: The policy's factor on kp per robot (1 for CVT). Shape (n,).
        removed: Robots removed by a fault, which nobody keeps clear of. Shape (n,) bool.
        coasting: Robots nobody steers (motors off), obstacles whose step is ``coast``; None
            for none. Shape (n,) bool.
        coast: The coasting robots' steps this tick, velocity times the control period (the
            others' rows are not read); None when nobody coasts. Shape (n, 2) [m].
    """

    positions: np.ndarray
    targets: np.ndarray
    gains: np.ndarray
    removed: np.ndarray
    coasting: np.ndarray | None = None
    coast: np.ndarray | None = None


class Solution(NamedTuple):
    """A solver's answer for one tick.

    Attributes:
        velocities: Velocity per robot over the control period. Shape (n, 2) [m/s]; zero for a
            held robot.
        held: Robots whose problem failed to solve, which hold their positions. Shape (n,) bool.
        solved_qp: Whether a QP was solved (False: the closed form's answer sufficed).
        closest: The smallest centre distance of two robots at ``positions`` [m], where the
            solver measured every pair with :func:`~masnet_mj.metrics.min_pair_distance`'s
            arithmetic; None where it did not.
    """

    velocities: np.ndarray
    held: np.ndarray
    solved_qp: bool
    closest: float | None = None


class SafetySolver(abc.ABC):
    """A way of solving the safety layer's QP: one method to implement, one hook."""

    #: The name callers choose it by (see the module docstring).
    name: ClassVar[str]

    @abc.abstractmethod
    def solve(self, problem: SafetyProblem) -> Solution:
        """This tick's velocities; a failure holds the robots it concerns, never raises."""

    def reset(self) -> None:  # noqa: B027 - a hook, deliberately empty by default
        """A new run: forget what earlier ticks left (remembered groups, last steps)."""


def choose(
    requested: str, *, n_robots: int, coupling: str, coasting: bool, closed_form: bool
) -> str:
    """The solver that runs this tick: the one place the choice is made.

    Args:
        requested: One of :data:`SOLVER_CHOICES`.
        n_robots: The robots in the scene.
        coupling: ``safety.coupling``: ``"split"`` always takes the split solver.
        coasting: Whether some robot coasts this tick. The whole-scene QP would steer it as if
            driven; the grouped QPs take its step as given, so they take the tick at any size.
        closed_form: Whether the scene has the closed form (robots that are copies of
            models/robot.xml), which the grouped and split solvers are built from; without it
            every tick is the whole-scene QP.

    Returns:
        A solver's name (the module docstring's table).
    """
    if requested not in SOLVER_CHOICES:
        raise ValueError(f"unknown safety solver {requested!r}; choose from {SOLVER_CHOICES}")
    if not closed_form:
        return "qp"
    if coupling == "split":
        return "split"
    if coasting:
        return "grouped"
    if requested == "auto":
        # Above a few dozen robots, independent QPs per group of binding pairs beat one
        # whole-scene QP (docs/swarm.md); below, the whole scene is one small QP.
        return "grouped" if n_robots > GROUPED_SAFETY_ABOVE else "closed-form"
    return requested
