"""Many two-dimensional QPs at once: for each robot, the step nearest its target step (in a
diagonal metric) inside its box and its own half-planes, by Seidel's incremental method,
vectorised over the robots.

Each problem is

    min_x  sum_k h_k (x_k - s_k)^2 / 2    s.t.   lo <= x <= hi,   a_r . x <= b_r  (r < K),

over x in R^2, with h > 0. Its optimum over the box alone is clip(s, lo, hi) (the metric is
diagonal). The rows are then added one at a time. If the optimum so far meets row r it stays the
optimum; if not, the new optimum lies on row r's line (were it strictly inside the half-plane,
the segment from it to the old optimum, which is feasible for the earlier constraints, would hold
a feasible point of lower cost: the objective is strictly convex). On the line
x = p0 + t d, p0 the metric projection of s onto it and d the line's direction, the cost is
constant + c t^2, so the new optimum is the t nearest 0 in the interval the box and the earlier
rows leave; an empty interval means the problem is infeasible. This is exact, up to rounding, in
at most K line searches per problem; the loop runs over the row slot r, each pass a few numpy
calls over all the problems that violate their row r.

Plain numpy: neither mujoco nor mink is imported here.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

#: How far [m of dq] a solution may be outside a row or the box, beyond which it is infeasible:
#: rows and box bounds are relaxed by this much (the steps are ~1e-3 m, their rounding ~1e-19).
TOLERANCE = 1e-14
#: A row whose normal is this close to perpendicular to the line searched (|a . d| for unit
#: vectors) is taken as parallel to it: met along the whole line or nowhere on it.
PARALLEL = 1e-12
#: A quarter turn: (a_x, a_y) -> (-a_y, a_x), applied to the reversed vector (a_y, a_x).
_TURN = np.array([-1.0, 1.0])


class PlanarSolution(NamedTuple):
    """The optima of :func:`solve_planar`.

    Attributes:
        x: Each problem's optimum (any point where it is infeasible). Shape (m, 2).
        feasible: Whether the problem has a solution. Shape (m,) bool.
    """

    x: np.ndarray
    feasible: np.ndarray


def solve_planar(
    target: np.ndarray,
    metric: np.ndarray,
    lo: np.ndarray,
    hi: np.ndarray,
    normals: np.ndarray,
    bounds: np.ndarray,
) -> PlanarSolution:
    """Solve m independent two-dimensional QPs (see the module docstring).

    Args:
        target: Each problem's unconstrained optimum s. Shape (m, 2).
        metric: The cost's diagonal h, positive. Shape (m, 2).
        lo: Lower bounds of x, at most ``hi``. Shape (m, 2).
        hi: Upper bounds of x. Shape (m, 2).
        normals: Unit normals a_r of each problem's rows; an unused slot is (0, 0) with bound
            +inf. Shape (m, K, 2).
        bounds: Their bounds b_r. Shape (m, K).

    Returns:
        The optima and which problems have one.
    """
    x = np.minimum(np.maximum(target, lo), hi)
    feasible = np.ones(len(x), dtype=bool)
    if normals.shape[1] > 1:
        # The rows the box's optimum breaks most, first: those likely hold the optimum, which
        # later rows then rarely break (fewer line searches; the optimum is the same).
        excess = np.einsum("irk,ik->ir", normals, x) - bounds
        order = np.argsort(-excess, axis=1, kind="stable")
        normals = np.take_along_axis(normals, order[:, :, None], axis=1)
        bounds = np.take_along_axis(bounds, order, axis=1)
    for slot in range(normals.shape[1]):
        normal, bound = normals[:, slot], bounds[:, slot]
        broken = np.flatnonzero(np.einsum("ij,ij->i", normal, x) > bound + TOLERANCE)
        if len(broken):
            x[broken], feasible[broken] = _line_search(
                target[broken], metric[broken], lo[broken], hi[broken],
                normals[broken, : slot + 1], bounds[broken, : slot + 1],
            )  # fmt: skip
    return PlanarSolution(x=x, feasible=feasible & _meets(x, lo, hi, normals, bounds))


def _line_search(
    s: np.ndarray, h: np.ndarray, lo: np.ndarray, hi: np.ndarray, a: np.ndarray, b: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The optimum on the line of each problem's last row (shapes (v, 2), (v, 2), (v, 2),
    (v, 2), (v, j + 1, 2), (v, j + 1): target, metric, box, the rows so far), subject to the
    box and the earlier rows, and whether it exists. Shapes (v, 2), (v,) bool."""
    line, offset = a[:, -1], b[:, -1]
    # p0: the metric projection of s onto the line a . x = b; d: the line's direction.
    scaled = line / h
    excess = (np.einsum("ij,ij->i", line, s) - offset) / np.einsum("ij,ij->i", line, scaled)
    p0 = s - excess[:, None] * scaled
    d = line[:, ::-1] * _TURN
    # The box (x_k <= hi_k, -x_k <= -lo_k) and the earlier rows, as coef t <= room.
    v, j = len(s), a.shape[1] - 1
    coef, room = np.empty((v, 4 + j)), np.empty((v, 4 + j))
    coef[:, :2], coef[:, 2:4] = d, -d
    room[:, :2], room[:, 2:4] = hi - p0, p0 - lo
    np.einsum("irk,ik->ir", a[:, :j], d, out=coef[:, 4:])
    np.einsum("irk,ik->ir", a[:, :j], p0, out=room[:, 4:])
    np.subtract(b[:, :j], room[:, 4:], out=room[:, 4:])
    room += TOLERANCE
    ahead, behind = coef > PARALLEL, coef < -PARALLEL
    # Unused row slots have coef 0 and room +inf: parallel and met. (Where the mask is off,
    # the quotient is not used; errstate hides its 0/0.)
    with np.errstate(divide="ignore", invalid="ignore"):
        quotient = room / coef
    t_high = np.min(np.where(ahead, quotient, np.inf), axis=1)
    t_low = np.max(np.where(behind, quotient, -np.inf), axis=1)
    feasible = (t_low <= t_high) & np.all(ahead | behind | (room >= 0.0), axis=1)
    t = np.where(feasible, np.minimum(np.maximum(0.0, t_low), t_high), 0.0)
    return p0 + t[:, None] * d, feasible


def _meets(
    x: np.ndarray, lo: np.ndarray, hi: np.ndarray, normals: np.ndarray, bounds: np.ndarray
) -> np.ndarray:
    """Whether each x meets its box and rows within twice TOLERANCE (a last check of the
    rounding of the line searches). Shape (m,) bool."""
    slack = 2.0 * TOLERANCE
    in_box = np.all((x >= lo - slack) & (x <= hi + slack), axis=1)
    rows = np.einsum("irk,ik->ir", normals, x) <= bounds + slack
    return in_box & np.all(rows, axis=1)
