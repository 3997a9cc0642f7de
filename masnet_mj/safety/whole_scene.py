"""The whole-scene solvers: mink's QP over every robot at once (``"qp"``, the reference), and
the same QP skipped where the closed form is its solution (``"closed-form"``).

Both hold every robot when the QP fails (a solver error, or a non-finite answer): the PD law then
brakes each robot to a stop, which is safe whatever made the solve fail.
"""

from __future__ import annotations

import mink
import numpy as np
import qpsolvers

from masnet_mj.safety.closed_form import SeparableStep
from masnet_mj.safety.ik_problem import IkProblem
from masnet_mj.safety.solver import SafetyProblem, SafetySolver, Solution
from masnet_mj.safety.tuning import Tuning

#: What a failed solve raises: mink's and the solver's errors, and numpy's on a bad problem.
SOLVE_ERRORS = (mink.MinkError, qpsolvers.QPError, ValueError, np.linalg.LinAlgError)


class WholeSceneQp(SafetySolver):
    """mink's QP over the whole scene, solved every tick: the reference every other solver's
    parity test compares against.

    Args:
        scene: The whole scene's IK problem (its collision limit reads the removed robots).
        tuning: The limits' gains.
    """

    name = "qp"

    def __init__(self, scene: IkProblem, tuning: Tuning) -> None:
        self.scene = scene
        self.tuning = tuning
        n = len(scene.qpos_adr)
        # Nobody held: one read-only array handed out by every successful tick.
        self._nobody = np.zeros(n, dtype=bool)
        self._nobody.flags.writeable = False
        self._everybody = np.ones(n, dtype=bool)
        self._everybody.flags.writeable = False

    def solve(self, problem: SafetyProblem) -> Solution:
        """See :meth:`SafetySolver.solve`. Coasting robots are steered as if driven."""
        return self._qp(problem, closest=None)

    def _qp(self, problem: SafetyProblem, closest: float | None) -> Solution:
        positions = problem.positions
        try:
            v = self.scene.solve(
                positions, problem.targets, self.tuning.approach_fraction(problem.gains)
            )
        except SOLVE_ERRORS:
            return Solution(np.zeros_like(positions), self._everybody, True, closest)
        if not np.all(np.isfinite(v)):
            return Solution(np.zeros_like(positions), self._everybody, True, closest)
        return Solution(v, self._nobody, True, closest)


class ClosedFormFirst(WholeSceneQp):
    """The whole-scene QP, with the closed form tried first: where no collision row binds, its
    step is the QP's solution and the QP is skipped (the same answer, in microseconds).

    Args:
        scene: The whole scene's IK problem.
        tuning: The limits' gains.
        separable: The closed form over the same tasks and limits.
    """

    name = "closed-form"

    def __init__(self, scene: IkProblem, tuning: Tuning, separable: SeparableStep) -> None:
        super().__init__(scene, tuning)
        self.separable = separable

    def solve(self, problem: SafetyProblem) -> Solution:
        """See :meth:`SafetySolver.solve`. ``closest``: what the closed form measured of these
        positions, if it got that far (the loop then reuses it)."""
        # alpha = approach_fraction(gains), kept while the gains stay the same.
        fast = self.separable.solve_gains(problem.positions, problem.targets, problem.gains)
        measured = self.separable.closest
        closest = None if measured is None else measured[1]
        if fast is not None:
            return Solution(fast, self._nobody, False, closest)
        return self._qp(problem, closest)
