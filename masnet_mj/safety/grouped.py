"""The grouped path of :class:`~masnet_mj.safety.mink_layer.MinkSafety`: each tick's QP solved
per group of interacting robots, from where the last ticks' groups left off.

Every robot first takes its own closed-form step
(:meth:`~masnet_mj.safety.closed_form.SeparableStep.steps`); robots joined by a collision row
that this does not meet are merged into groups, and each group is solved apart
(:class:`~masnet_mj.safety.group_qp.GroupQp`) until no row between two groups binds; why that
is the whole-scene QP's optimum is in :mod:`~masnet_mj.safety.groups`. Since any partition is
a valid start, a tick starts from groups remembered from the last ticks
(:class:`~masnet_mj.safety.groups.PairMemory`, :meth:`GroupedSolver.remember`), with the
robots about to press into a crowd's group joined to it (:meth:`GroupedSolver._starting_groups`),
and those groups are solved before any row between groups is checked. Neither changes an
answer, only how many group QPs a tick takes: in a packed crowd (swarm-1000's start), one
sparse solve of ~1000 robots per tick (1.1 on average) instead of 2-3.

Plain numpy and scipy: neither mujoco nor mink is imported here.
"""

from __future__ import annotations

import numpy as np

from masnet_mj.safety.closed_form import DAMPING, SeparableStep
from masnet_mj.safety.group_qp import SPARSE_ABOVE, GroupQp, GroupQpError
from masnet_mj.safety.groups import (
    PairMemory,
    members_by_group,
    merge_groups,
    pairs_by_group,
    pairs_within,
)
from masnet_mj.safety.rows import PairGeometry
from masnet_mj.safety.solver import SafetyProblem, SafetySolver, Solution
from masnet_mj.safety.tuning import Tuning

#: Ticks a pair tight, or joining two groups, in a crowd's group stays in the next ticks'
#: starting groups (:meth:`GroupedSolver.remember`). Any value gives the same answers, only
#: other groups on the way.
SEED_TICKS = 25


#: How close [m of dq] a guessed step may come to a row's bound for the robot to join a crowd's
#: group before it is solved (:meth:`GroupedSolver._starting_groups`).
NEAR_MARGIN = 1e-3


class GroupedSolver(SafetySolver):
    """The grouped QP of every tick (the solver named ``"grouped"``).

    Args:
        separable: The closed form, whose arrays (mink's) the group QPs are built from.
        hull_radius: Each robot's sphere hull radius. Shape (n,) [m].
        tuning: The limits' gains.
    """

    name = "grouped"

    def __init__(self, separable: SeparableStep, hull_radius: np.ndarray, tuning: Tuning) -> None:
        self.separable = separable
        self.hull_radius = hull_radius
        self.tuning = tuning
        self.dt = tuning.dt
        #: The largest centre distance of a pair in range [m].
        self.reach = float(
            2 * hull_radius.max() + tuning.detection_distance + SeparableStep.RANGE_SLACK
        )
        #: The QP of any group.
        self.qp = GroupQp(
            weight=separable.weight,
            damping=DAMPING,
            site_offset=separable.site_offset,
            lower=separable.lower,
            upper=separable.upper,
            step_limit=separable.step_limit,
            hull_radius=hull_radius,
            tuning=tuning,
        )
        self.seeds = PairMemory(len(hull_radius))
        #: The last tick's displacement per robot (zero if held). Shape (n, 2) [m].
        self.last_step = np.zeros((len(hull_radius), 2))
        #: Group QPs solved since construction, and the largest group.
        self.group_solves = self.largest_group = 0

    def reset(self) -> None:
        """A new run: no remembered groups, no last steps."""
        self.seeds = PairMemory(len(self.hull_radius))
        self.last_step = np.zeros_like(self.last_step)

    def solve(self, problem: SafetyProblem) -> Solution:
        """See :meth:`SafetySolver.solve`; the robots of a group that failed are held (the
        module docstring has the loop). ``solved_qp``: at least one group QP ran."""
        solves = self.group_solves
        positions, targets, gains, removed, coasting, coast = problem
        alpha = self.tuning.approach_fraction(gains)
        separable, n = self.separable, len(positions)
        step, trusted = separable.steps(positions, targets, alpha)
        step, fixed = self.coasting_steps(positions, step, coasting, coast)
        v = step / self.dt
        pairs = self.pairs_in_reach(positions, removed, coasting)
        first, second = pairs[:, 0], pairs[:, 1]
        # Every pair within reach, measured once for the tick (:mod:`~masnet_mj.safety.rows`).
        measured = PairGeometry.of_hulls(positions, pairs, self.hull_radius)
        labels = self._starting_groups(step, pairs, measured)
        merged = [pairs[:0]]
        held = np.zeros(n, dtype=bool)
        # A robot whose closed form cannot be trusted is solved by the QP, which reports why;
        # robots of a seeded group are solved together.
        pending = np.flatnonzero(~trusted | (np.bincount(labels, minlength=n)[labels] > 1))
        while True:
            # Pending groups are solved before any row between groups is checked.
            joined = pairs[:0]
            if not len(pending):
                cross = np.flatnonzero(labels[first] != labels[second])
                joined = pairs[cross[separable.binds(measured.take(cross), step)]]
                if not len(joined):
                    break
            labels = merge_groups(labels, joined)
            merged.append(joined)
            groups = np.unique(labels[np.concatenate([joined.ravel(), pending])])
            pending = pending[:0]
            for members, inside in zip(
                members_by_group(labels, groups), pairs_by_group(labels, pairs, groups), strict=True
            ):
                # The group's pairs as the tick measured them: its QP's rows read them.
                v[members], held[members] = self.solve_group(
                    members, measured.take(inside), positions, targets, alpha, fixed
                )
                step[members] = np.where(held[members, None], 0.0, v[members] * self.dt)
        tight = pairs[separable.binds(measured, step)]
        self.remember(tight, np.concatenate(merged), labels)
        self.last_step = np.where(held[:, None], 0.0, step)
        v[held] = 0.0
        return Solution(v, held, self.group_solves != solves)

    def _starting_groups(
        self, step: np.ndarray, pairs: np.ndarray, measured: PairGeometry
    ) -> np.ndarray:
        """Group label per robot to start the tick from, shape (n,) int: the remembered groups,
        and into each of more than SPARSE_ABOVE robots every robot that a row would nearly
        bind to it, guessing the group's steps from the last tick's and the others' from the
        closed form (``step``, shape (n, 2) [m]). Such a robot would otherwise join only
        once the group is solved, and cost a second solve of it; one too many costs little."""
        n = len(step)
        labels = merge_groups(np.arange(n), self.seeds.pairs())
        size = np.bincount(labels, minlength=n)[labels]
        crowd = size > SPARSE_ABOVE
        if not crowd.any():
            return labels
        first, second = pairs[:, 0], pairs[:, 1]
        edge = np.flatnonzero(
            (crowd[first] != crowd[second]) | (crowd[first] & (labels[first] != labels[second]))
        )
        guess = np.where(crowd[:, None], self.last_step, step)
        rows = measured.take(edge)
        room = self.separable.rule.room(rows.gap)
        near = (rows.gap <= 0.0) | (rows.closing(guess, floor=1e-12) > room - NEAR_MARGIN)
        return merge_groups(labels, pairs[edge[near]])

    def remember(self, tight: np.ndarray, joined: np.ndarray, labels: np.ndarray) -> None:
        """Start the next ticks from the groups of this tick's tight pairs (rows its solution
        meets with equality, or fails) and of the pairs that joined two of its groups
        (shapes (m, 2) int; ``labels``, shape (n,) int, are its final groups).

        In a group holding a set of more than :data:`~masnet_mj.safety.group_qp.SPARSE_ABOVE`
        robots coupled by tight rows, both are remembered for SEED_TICKS ticks (a group that
        is only large because its robots' closed-form steps crossed, as on a first tick, is
        not such a group). A packed crowd pressing outwards is one such set, whose tight rows
        change from tick to tick: started from the last tick's alone, its group loses a few
        robots, which its solution then pushes into, and is solved a second time with them
        (swarm-1000's packed start: 2.4 sparse solves of ~2000 dofs per tick; 1.3 so).
        Elsewhere a tight pair is remembered for the next tick and a joined one not at all:
        robots that no longer interact are better apart, their QPs being smaller.
        """
        n = len(labels)
        crowd = np.zeros(n, dtype=bool)
        if len(tight) >= SPARSE_ABOVE:  # fewer tight pairs couple at most SPARSE_ABOVE robots
            component = merge_groups(np.arange(n), tight)
            coupled = (np.bincount(component, minlength=n) > SPARSE_ABOVE)[component]
            crowd[labels[coupled]] = True  # the groups holding such a set
        both = np.concatenate([tight, joined])
        near = crowd[labels[both[:, 0]]]
        alone = np.repeat([1, 0], [len(tight), len(joined)])
        self.seeds.remember(both, np.where(near, SEED_TICKS, alone))

    def pairs_in_reach(
        self, positions: np.ndarray, removed: np.ndarray, coasting: np.ndarray | None
    ) -> np.ndarray:
        """The pairs within reach that may have a row, shape (m, 2) int: none with a removed
        robot, nor of two coasting robots (nobody steers either to keep them apart)."""
        pairs = pairs_within(positions, self.reach)
        if removed.any():
            pairs = pairs[~removed[pairs].any(axis=1)]
        if coasting is not None:
            pairs = pairs[~coasting[pairs].all(axis=1)]
        return pairs

    def coasting_steps(
        self,
        positions: np.ndarray,
        step: np.ndarray,
        coasting: np.ndarray | None,
        coast: np.ndarray | None,
    ) -> tuple[np.ndarray, np.ndarray | None]:
        """The steps with each coasting robot's replaced by its ``coast`` clipped into its box
        (a robot at a wall stops there), and those given steps, NaN for the steered robots
        (shapes (n, 2) [m]; None without coasting robots). A non-finite coast (no velocity
        known) is taken as 0."""
        if coasting is None or coast is None:
            return step, None
        lo, hi = self.separable.box(positions)
        given = np.minimum(
            np.maximum(np.nan_to_num(coast, nan=0.0, posinf=0.0, neginf=0.0), lo), hi
        )
        fixed = np.where(coasting[:, None], given, np.nan)
        return np.where(coasting[:, None], fixed, step), fixed

    def solve_group(
        self,
        members: np.ndarray,
        pairs: np.ndarray | PairGeometry,
        positions: np.ndarray,
        targets: np.ndarray,
        alpha: np.ndarray,
        fixed: np.ndarray | None = None,
    ) -> tuple[np.ndarray, bool]:
        """One group's velocity, shape (k, 2) [m/s] (zero if failed), and whether it failed;
        ``pairs``: the group's robot pairs, shape (m, 2) int, or as the tick measured them;
        ``fixed``: every robot's given step, NaN where the QP chooses it (or None)."""
        self.group_solves += 1
        self.largest_group = max(self.largest_group, len(members))
        try:
            given = None if fixed is None else fixed[members]
            v = self.qp.solve(members, pairs, positions, targets, alpha, given)
        except (GroupQpError, ValueError, np.linalg.LinAlgError):
            return np.zeros((len(members), 2)), True
        if not np.all(np.isfinite(v)):
            return np.zeros((len(members), 2)), True
        return v, False
