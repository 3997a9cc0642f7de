"""The split coupling of :class:`~masnet_mj.safety.mink_layer.MinkSafety`
(``safety.coupling = "split"``): every robot solves its own QP, keeping its share of each
pair's collision row.

mink's QP couples two robots in range through one row, n . (dq_a - dq_b) <= b (see
:class:`~masnet_mj.safety.closed_form.SeparableStep`). Split, robot a keeps n . dq_a <= c and
robot b keeps -n . dq_b <= b - c: the two sum to the pair's row, so steps that meet their
shares meet the row, whatever c is. Every other limit (the box of VelocityLimit and
ConfigurationLimit) and the task are the robot's own, so what is left is one QP of two dofs
per robot, all solved exactly at once (:func:`~masnet_mj.safety.planar_qp.solve_planar`).
These are the decentralised safety barrier certificates of Wang, Ames and Egerstedt (IEEE
T-RO 2017), with the room of a pair shared by what the two intend instead of in halves:

1. First shares (:func:`_first_shares`): half of the room, shifted by the pair's intents (each
   robot's step were it alone), clipped to [0, b] so that standing still meets both rows: no
   robot is committed to move, and with every gap above min_distance every robot has a step.
2. Further rounds (:func:`_shares_of_use`, :data:`ROUNDS` in all): each robot keeps what its
   last step used of the row plus half of what the two left unused. Its last step still meets
   its share, so no robot's cost rises, and a follower behind a leader that moves away gains
   half of the room the leader made, each round.

A coasting robot (motors off, its step given) keeps no share: its neighbour keeps the whole
row, the given step moved to its bound.

The shares are more cautious than the joint optimum (a robot may not close a gap faster than
its share, even where its neighbour would have made more room), never less safe. Where they
leave a robot no step at all (within min_distance of neighbours on opposite sides, all of which
it must part from, or of one against a wall), the robots within reach of it are solved jointly
(:class:`~masnet_mj.safety.group_qp.GroupQp`, the grouped path's QP), with the whole rows among
them and their other neighbours' split steps given.

Plain numpy and scipy: neither mujoco nor mink is imported here.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from masnet_mj.safety.grouped import GroupedSolver
from masnet_mj.safety.groups import members_by_group, merge_groups
from masnet_mj.safety.planar_qp import solve_planar
from masnet_mj.safety.solver import SafetyProblem, SafetySolver, Solution

#: Rounds of planar solves a tick: the first from the intents' shares, each further one from
#: what the last round's steps used (:func:`_shares_of_use`), closing half of what a robot held
#: back by its share could still gain each time (docs/safety.md has the measured effect).
ROUNDS = 3


class _Rows(NamedTuple):
    """A tick's collision rows: the pairs (a, b), shape (r, 2) int, their unit normals from a
    to b, shape (r, 2), and bounds, shape (r,) [m of dq]; which robots are steered, shape (n,)
    bool, and every robot's intended step (a coasting robot's given one), shape (n, 2) [m]."""

    pairs: np.ndarray
    normal: np.ndarray
    bound: np.ndarray
    steered: np.ndarray
    intent: np.ndarray


class SplitSolver(SafetySolver):
    """The split QPs of every tick (the solver named ``"split"``).

    Args:
        grouped: The grouped path, whose closed form, pairs, coasting steps and group QP this
            reuses.
    """

    name = "split"

    def __init__(self, grouped: GroupedSolver) -> None:
        self.grouped = grouped
        self.separable = grouped.separable
        self.metric = grouped.qp.hessian_diagonal  # the task weight plus mink's damping
        #: Since construction: rounds of planar solves, robots that no shares left a step
        #: (solved jointly), and the joint QPs that took.
        self.rounds = self.squeezed = self.joint_solves = 0
        #: The last tick's step per robot, shape (n, 2) [m] (zero at a run's start, and for a
        #: held robot): a tick's first shares keep it feasible where they can.
        self.last_step = np.zeros((len(self.metric), 2))

    def reset(self) -> None:
        """A new run: no last steps."""
        self.last_step = np.zeros_like(self.last_step)

    def solve(self, problem: SafetyProblem) -> Solution:
        """See :meth:`SafetySolver.solve`; a robot whose closed form cannot be trusted is held.
        ``solved_qp``: a round of planar QPs or a joint QP ran."""
        grouped = self.grouped
        solves = (grouped.group_solves, self.rounds)
        positions, targets, gains, removed, coasting, coast = problem
        alpha = grouped.tuning.approach_fraction(gains)
        grouped, separable, n = self.grouped, self.separable, len(positions)
        step, trusted = separable.steps(positions, targets, alpha)
        step, fixed = grouped.coasting_steps(positions, step, coasting, coast)
        intent = step.copy()  # the closed form's steps: what each robot would do alone
        steered = np.ones(n, dtype=bool) if coasting is None else ~coasting
        pairs, normal, bound = grouped.qp.pair_rows(
            grouped.pairs_in_reach(positions, removed, coasting), positions
        )
        # A robot whose closed form cannot be trusted (non-finite input, empty box) is held.
        held = ~trusted & steered
        active = trusted & steered
        first, second = pairs[:, 0], pairs[:, 1]
        target = separable.goal(positions, targets, alpha)
        lo, hi = separable.box(positions)
        point = _kept_points(pairs, normal, bound, steered, intent, self.last_step, active, lo, hi)
        mine = _first_shares(
            normal, bound, intent[first], intent[second], point[first], point[second]
        )
        feasible = self._solve_rounds(
            _Rows(pairs, normal, bound, steered, intent), mine, active, target, lo, hi, step
        )
        step[held] = 0.0
        squeezed = ~feasible & active
        if squeezed.any():
            self._solve_squeezed(squeezed, pairs, positions, targets, alpha, step, fixed, held)
        self.last_step = np.where(held[:, None], 0.0, step)
        v = step / separable.dt
        v[held] = 0.0
        return Solution(v, held, (grouped.group_solves, self.rounds) != solves)

    def _solve_rounds(
        self,
        rows: _Rows,
        mine: np.ndarray,
        active: np.ndarray,
        target: np.ndarray,
        lo: np.ndarray,
        hi: np.ndarray,
        step: np.ndarray,
    ) -> np.ndarray:
        """:data:`ROUNDS` rounds of planar solves from the first shares ``mine`` (shape (r,)
        [m of dq]), writing each solved robot's step into ``step`` (shape (n, 2) [m]); returns
        which robots have one, shape (n,) bool. ``target``, ``lo``, ``hi``: every robot's
        unconstrained step and box, shapes (n, 2) [m]; ``active``: the robots solved."""
        pairs, normal, bound, steered, intent = rows
        n = len(step)
        both = steered[pairs].all(axis=1)
        owner, row_normal = _row_owners(pairs, normal, steered)
        robots = np.flatnonzero(active & (np.bincount(owner, minlength=n) > 0))
        feasible = np.ones(n, dtype=bool)
        if not len(robots):
            return feasible
        layout = _Layout(owner, robots)
        normals = layout.pad(row_normal, 0.0)
        # Round 1 solves every robot with a row; a later round those whose step a row held
        # back (the others are at their box-clipped target, optimal whatever their rows).
        solving = np.ones(len(robots), dtype=bool)
        alone = np.minimum(np.maximum(target[robots], lo[robots]), hi[robots])
        for round_ in range(ROUNDS):
            chosen = np.flatnonzero(solving)
            if not len(chosen):
                break
            self.rounds += 1
            bounds = layout.pad(_row_bounds(pairs, normal, bound, steered, intent, mine), np.inf)
            some = robots[chosen]
            solution = solve_planar(
                target[some], self.metric[some], lo[some], hi[some], normals[chosen], bounds[chosen]
            )
            step[some], feasible[some] = solution.x, solution.feasible
            if round_ < ROUNDS - 1:
                mine = _shares_of_use(
                    pairs, normal, bound, step, mine, both & feasible[pairs].all(axis=1)
                )
                solving = feasible[robots] & np.any(step[robots] != alone, axis=1)
        return feasible

    def _solve_squeezed(
        self,
        squeezed: np.ndarray,
        pairs: np.ndarray,
        positions: np.ndarray,
        targets: np.ndarray,
        alpha: np.ndarray,
        step: np.ndarray,
        fixed: np.ndarray | None,
        held: np.ndarray,
    ) -> None:
        """Solve each squeezed robot (shape (n,) bool) jointly with the steered robots in range
        of it, one group QP per connected set of them, with the whole rows among them and the
        rows to their other neighbours, whose steps (split, or coasting) are given. ``step`` and
        ``held`` (shapes (n, 2) [m], (n,) bool) are written in place. ``pairs`` are the pairs in
        range, shape (r, 2) int."""
        n = len(positions)
        self.squeezed += int(squeezed.sum())
        given = np.full((n, 2), np.nan) if fixed is None else fixed.copy()
        free = squeezed.copy()
        free[pairs[squeezed[pairs].any(axis=1)].ravel()] = True
        free &= np.isnan(given[:, 0])  # a coasting robot's step stays given
        labels = merge_groups(np.arange(n), pairs[free[pairs].all(axis=1)])
        for members in members_by_group(labels, np.unique(labels[free])):
            chosen = np.zeros(n, dtype=bool)
            chosen[members] = True
            rows = pairs[chosen[pairs].any(axis=1)]  # every row of a member
            group = np.unique(rows.ravel()) if len(rows) else members
            ring = group[~chosen[group]]
            given[ring] = np.where(np.isnan(given[ring]), step[ring], given[ring])
            self.joint_solves += 1
            v, failed = self.grouped.solve_group(group, rows, positions, targets, alpha, given)
            step[members] = 0.0 if failed else v[chosen[group]] * self.separable.dt
            held[members] = failed
            given[ring] = np.nan if fixed is None else fixed[ring]


def _kept_points(
    pairs: np.ndarray,
    normal: np.ndarray,
    bound: np.ndarray,
    steered: np.ndarray,
    intent: np.ndarray,
    last: np.ndarray,
    active: np.ndarray,
    lo: np.ndarray,
    hi: np.ndarray,
) -> np.ndarray:
    """A step per robot that its first shares will allow, shape (n, 2) [m]: the first of its
    intent (its step alone), its last step (if inside today's box) and zero (standing still)
    at which every row holds with both of its robots at their points. Every robot starts at its
    intent; each robot of a row the points break moves on to its next point, until no row is
    broken (a row of two robots at rest holds unless it asks them to part, and then is left
    to the fallback). So where no row binds at the steps alone, each robot's share allows its
    step alone, which is then its optimum, the joint QP's answer too. A coasting robot's point
    is its given step (``intent``). Shapes: ``pairs`` (r, 2) int, ``normal`` (r, 2),
    ``bound`` (r,), ``steered`` and ``active`` (n,) bool, ``intent``, ``last``, ``lo``,
    ``hi`` (n, 2)."""
    a, b = pairs[:, 0], pairs[:, 1]
    has_last = np.all((last >= lo) & (last <= hi), axis=1) & np.any(last != 0.0, axis=1)
    candidates = np.stack([intent, np.where(has_last[:, None], last, 0.0), np.zeros_like(last)])
    # 0: intent, 1: last step, 2: at rest; a coasting robot stays at 0, its given step.
    level = np.where(active, 0, np.where(steered, 2, 0))
    robots = np.arange(len(level))
    while True:
        point = candidates[level, robots]
        closing = np.einsum("ij,ij->i", normal, point[a] - point[b])
        broken = closing > bound
        ends = np.concatenate([a[broken], b[broken]])
        ends = ends[active[ends] & (level[ends] < 2)]
        if not len(ends):
            return point
        level[ends] += 1


def _first_shares(
    normal: np.ndarray,
    bound: np.ndarray,
    intent_a: np.ndarray,
    intent_b: np.ndarray,
    point_a: np.ndarray,
    point_b: np.ndarray,
) -> np.ndarray:
    """A tick's first share c of each row n . (dq_a - dq_b) <= b, robot a's: half of the room,
    shifted by the pair's intents (a intends to close n . s_a, b intends -n . s_b),
    (b + n . (s_a + s_b)) / 2, clipped to [n . x_a, b + n . x_b] so that both robots' points x
    (:func:`_kept_points`: the intent, the last step, or standing still) meet their shares;
    b / 2 where that is empty (a pair within min_distance, both at rest: both must part).
    Shapes (r, 2), (r,), then four (r, 2) -> (r,) [m of dq]."""
    toward = np.einsum("ij,ij->i", normal, intent_a + intent_b)
    lowest = np.einsum("ij,ij->i", normal, point_a)
    highest = bound + np.einsum("ij,ij->i", normal, point_b)
    share = np.minimum(np.maximum(0.5 * (bound + toward), lowest), highest)
    return np.where(lowest <= highest, share, 0.5 * bound)


def _shares_of_use(
    pairs: np.ndarray,
    normal: np.ndarray,
    bound: np.ndarray,
    step: np.ndarray,
    mine: np.ndarray,
    shared: np.ndarray,
) -> np.ndarray:
    """The next round's shares: each robot keeps what its step uses of the row and half of
    what the two leave, c = u_a + (b - u_a - u_b) / 2 with u_a = n . dq_a, u_b = -n . dq_b
    (so each robot's step still meets its row, and a robot held back by its share gains
    room that its neighbour left). Only for ``shared`` pairs (two steered robots, both with a
    step), the others keep ``mine``. Shapes (r, 2) int, (r, 2), (r,), (n, 2), (r,), (r,) bool
    -> (r,) [m of dq]."""
    use_a = np.einsum("ij,ij->i", normal, step[pairs[:, 0]])
    use_b = -np.einsum("ij,ij->i", normal, step[pairs[:, 1]])
    return np.where(shared, use_a + 0.5 * (bound - use_a - use_b), mine)


def _row_owners(
    pairs: np.ndarray, normal: np.ndarray, steered: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Who keeps each pair's row n . (dq_a - dq_b) <= b: a steered a keeps n . dq_a <= ..., a
    steered b keeps -n . dq_b <= ... (bounds: :func:`_row_bounds`, in the same order). Shapes
    (r, 2) int, (r, 2), (n,) bool -> the owners, shape (s,) int, and the rows' normals, shape
    (s, 2)."""
    keeps_a, keeps_b = steered[pairs[:, 0]], steered[pairs[:, 1]]
    owner = np.concatenate([pairs[keeps_a, 0], pairs[keeps_b, 1]])
    return owner, np.concatenate([normal[keeps_a], -normal[keeps_b]])


def _row_bounds(
    pairs: np.ndarray,
    normal: np.ndarray,
    bound: np.ndarray,
    steered: np.ndarray,
    intent: np.ndarray,
    mine: np.ndarray,
) -> np.ndarray:
    """The bounds of :func:`_row_owners`' rows, shape (s,) [m of dq]: for two steered robots
    a's n . dq_a <= c and b's -n . dq_b <= b - c (``mine`` = c), which sum to the pair's row;
    beside a coasting robot (given step f) the other keeps the whole row,
    n . dq_a <= b + n . f_b or -n . dq_b <= b - n . f_a.

    Args:
        pairs: (a, b) per row. Shape (r, 2) int.
        normal: Unit normal from a to b. Shape (r, 2).
        bound: The row's bound b. Shape (r,) [m of dq].
        steered: Which robots the QP steers. Shape (n,) bool.
        intent: Every robot's step; a coasting robot's given one. Shape (n, 2) [m].
        mine: a's share c of each row. Shape (r,) [m of dq].
    """
    a, b = pairs[:, 0], pairs[:, 1]
    both = steered[a] & steered[b]
    given_b = np.einsum("ij,ij->i", normal, intent[b])
    given_a = np.einsum("ij,ij->i", normal, intent[a])
    return np.concatenate(
        [
            np.where(both, mine, bound + given_b)[steered[a]],
            np.where(both, bound - mine, bound - given_a)[steered[b]],
        ]
    )


class _Layout:
    """Where each row of some robots goes in :func:`solve_planar`'s padded arrays, worked out
    once a tick: the rows of ``robots`` (sorted, at least one, shape (m,) int) by owner (shape
    (s,) int),
    K = the most rows a robot keeps; rows of other robots are left out."""

    def __init__(self, owner: np.ndarray, robots: np.ndarray) -> None:
        order = np.argsort(owner, kind="stable")
        index = np.searchsorted(robots, owner[order])
        kept = (index < len(robots)) & (robots[np.minimum(index, len(robots) - 1)] == owner[order])
        self.take, self.index = order[kept], index[kept]
        count = np.bincount(self.index, minlength=len(robots))
        start = np.concatenate([[0], np.cumsum(count)[:-1]]).astype(int)
        self.slot = np.arange(len(self.index)) - start[self.index]
        self.shape = (len(robots), int(count.max()) if len(count) else 0)

    def pad(self, values: np.ndarray, fill: float) -> np.ndarray:
        """``values`` (one per row, shape (s, ...)) as shape (m, K, ...), ``fill`` elsewhere."""
        padded = np.full(self.shape + values.shape[1:], fill)
        padded[self.index, self.slot] = values[self.take]
        return padded
