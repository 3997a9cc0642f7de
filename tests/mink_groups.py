"""mink's QP of a group of robots solved apart, over a scene of just that many robots: the
reference the grouped path's numpy QP (masnet_mj.safety.group_qp.GroupQp) is tested against.

Test code: it builds Worlds, which the safety layer itself never does."""

from __future__ import annotations

import numpy as np

from masnet_mj.naming import robot_prefix
from masnet_mj.safety.ik_problem import IkProblem
from masnet_mj.safety.tuning import Tuning
from masnet_mj.world import World


class GroupProblems:
    """One :class:`IkProblem` per group size, over a scene of that many robots, built on first
    use and reused for every group of that size.

    A group's robots take the scene's first k robot slots; their joint ranges are copied from
    the whole scene's ConfigurationLimit at each solve, so the group's limits are the whole
    scene's limits restricted to its robots. The hulls and centre sites of the group scenes are
    models/robot.xml's, which ``MinkSafety`` checks against the whole scene.

    Args:
        lower: The whole scene's lower joint range ends per robot. Shape (n, 2) [m].
        upper: Its upper ends. Shape (n, 2) [m].
        tuning: The limits' gains.
    """

    def __init__(self, lower: np.ndarray, upper: np.ndarray, tuning: Tuning) -> None:
        self.lower = lower
        self.upper = upper
        self.tuning = tuning
        self.problems: dict[int, IkProblem] = {}

    def problem(self, size: int) -> IkProblem:
        """The problem over ``size`` robots."""
        if size not in self.problems:
            world = World.build(np.full((size, 2), 0.5), np.zeros((0, 2)))
            self.problems[size] = IkProblem(
                world.model,
                world.qpos_adr,
                world.dof_adr,
                [f"{robot_prefix(i)}center" for i in range(size)],
                world.hull_geom_ids,
                self.tuning,
            )
        return self.problems[size]

    def solve(
        self, members: np.ndarray, positions: np.ndarray, targets: np.ndarray, alpha: np.ndarray
    ) -> np.ndarray:
        """The velocity of the group's robots, solved apart. Shape (k, 2) [m/s].

        Args:
            members: The group's robot indices. Shape (k,) int.
            positions: Every robot's position. Shape (n, 2) [m].
            targets: Every robot's target. Shape (n, 2) [m].
            alpha: Every robot's task gain. Shape (n,).
        """
        problem = self.problem(len(members))
        configuration_limit = problem.built_limits[0]
        configuration_limit.lower[problem.qpos_adr] = self.lower[members]
        configuration_limit.upper[problem.qpos_adr] = self.upper[members]
        return problem.solve(positions[members], targets[members], alpha[members])
