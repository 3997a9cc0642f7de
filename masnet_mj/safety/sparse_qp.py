"""A large group's QP solved sparsely: piqp's interior point, then an exact active-set polish.

The QP of :mod:`~masnet_mj.safety.group_qp`, min x^T diag(h) x / 2 + c^T x s.t. G x <= b,
lo <= x <= hi, has a diagonal cost, simple bounds and four nonzeros per collision row; a packed
crowd makes one group of hundreds of robots, where daqp's dense active set costs O(k^3) per
solve (~0.2 s at 500 dofs) and piqp's sparse interior point ~7 ms. An interior point stops
near the optimum, not on it; the polish makes it exact: the rows and bounds it left (nearly)
tight are taken as equalities, the equality-constrained QP is solved through the Schur
complement G_F diag(h_F)^-1 G_F^T (sparse, symmetric positive definite when the tight rows are
independent over the free dofs), and the result is kept only if it is feasible and its
multipliers have the optimum's signs (the KKT conditions: it is then the unique optimum).
Otherwise the interior point's answer stands (within piqp's tolerance, 1e-12). Groups of at
most :data:`DENSE_POLISH_DOFS` dofs are polished with dense arrays and a Cholesky factor, the
rest with SuperLU: the same steps, where scipy.sparse's per-call overhead would otherwise cost
more than the arithmetic (swarm-100's packed crowd: ~200 dofs, 0.6 -> 0.13-0.4 ms a round).

Plain numpy, scipy and piqp: neither mujoco nor mink is imported here.
"""

from __future__ import annotations

import numpy as np
import piqp
import scipy.linalg
import scipy.sparse as sp
from scipy.sparse.linalg import splu

from masnet_mj.accelerators import DENSE_POLISH_DOFS

#: piqp's absolute and relative tolerances.
TOLERANCE = 1e-12
#: Slack [m of dq] below which a row or bound counts as tight for the polish.
TIGHT = 1e-9
#: Active-set corrections the polish may make.
POLISH_ROUNDS = 5
#: Largest violation [m of dq] of a row, bound or multiplier sign the polish may leave.
KKT_SLACK = 1e-12


def solve_sparse(
    hessian_diagonal: np.ndarray,
    cost: np.ndarray,
    rows: sp.csc_matrix,
    bound: np.ndarray,
    lo: np.ndarray,
    hi: np.ndarray,
) -> np.ndarray | None:
    """The QP's optimum, or None if piqp finds none.

    Args:
        hessian_diagonal: diag(h), positive. Shape (d,).
        cost: c. Shape (d,).
        rows: G. Shape (r, d).
        bound: b. Shape (r,).
        lo: Lower bounds, at most ``hi``. Shape (d,).
        hi: Upper bounds. Shape (d,).

    Returns:
        x. Shape (d,).
    """
    solver = piqp.SparseSolver()
    solver.settings.eps_abs = TOLERANCE
    solver.settings.eps_rel = TOLERANCE
    d = len(hessian_diagonal)
    diagonal = np.arange(d + 1)  # a diagonal CSC matrix's indices and pointers
    hessian = sp.csc_matrix((hessian_diagonal, diagonal[:-1], diagonal), shape=(d, d))
    solver.setup(hessian, cost, None, None, rows, None, bound, lo, hi)
    if solver.solve() != piqp.PIQP_SOLVED:
        return None
    x = np.array(solver.result.x)
    matrix = rows.toarray() if len(x) <= DENSE_POLISH_DOFS else rows
    polished = _polish(x, hessian_diagonal, cost, matrix, bound, lo, hi)
    return x if polished is None else polished


def _polish(
    x: np.ndarray,
    h: np.ndarray,
    c: np.ndarray,
    rows: sp.csc_matrix | np.ndarray,
    bound: np.ndarray,
    lo: np.ndarray,
    hi: np.ndarray,
) -> np.ndarray | None:
    """The optimum, from the active set that ``x`` suggests, corrected a few times (rows the
    equality solution violates join, rows with a negative multiplier leave), if it then meets
    the KKT conditions; else None. ``rows`` is G, sparse or dense."""
    at_lo, at_hi = x - lo < TIGHT, hi - x < TIGHT
    tight = bound - rows @ x < TIGHT
    for _ in range(POLISH_ROUNDS):
        solved = _equality_solution(h, c, rows, bound, lo, hi, at_lo, at_hi, tight)
        if solved is None:
            return None
        y, multiplier, gradient = solved
        violated = rows @ y > bound + KKT_SLACK
        negative = np.zeros_like(tight)
        negative[tight] = multiplier < -KKT_SLACK
        below, above = y < lo - KKT_SLACK, y > hi + KKT_SLACK
        wrong_lo = at_lo & ~at_hi & (gradient < -KKT_SLACK)
        wrong_hi = at_hi & ~at_lo & (gradient > KKT_SLACK)
        if not (violated.any() or negative.any() or below.any() or above.any()):
            if not (wrong_lo.any() or wrong_hi.any()):
                return y
        tight = (tight | violated) & ~negative
        at_lo, at_hi = (at_lo | below) & ~wrong_lo, (at_hi | above) & ~wrong_hi
    return None


def _equality_solution(
    h: np.ndarray,
    c: np.ndarray,
    rows: sp.csc_matrix | np.ndarray,
    bound: np.ndarray,
    lo: np.ndarray,
    hi: np.ndarray,
    at_lo: np.ndarray,
    at_hi: np.ndarray,
    tight: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """x, the tight rows' multipliers and the cost's reduced gradient with the tight rows as
    equalities and the dofs at a bound fixed there; None if the tight rows are dependent."""
    y = np.where(at_lo, lo, np.where(at_hi, hi, 0.0))
    free = ~(at_lo | at_hi)
    active = rows[np.flatnonzero(tight)]
    g_free = active[:, free]
    # x_F = -(c_F + G_F^T lam) / h_F with G_F x_F = b_T - G_B x_B: S lam = -rhs - G_F c_F / h_F.
    rhs = bound[tight] - active @ y
    multiplier = np.zeros(active.shape[0])
    if len(multiplier):
        solved = _schur_solve(g_free, 1.0 / h[free], -rhs - g_free @ (c[free] / h[free]))
        if solved is None:
            return None
        multiplier = solved
    y[free] = -(c[free] + g_free.T @ multiplier) / h[free]
    return y, multiplier, h * y + c + active.T @ multiplier


def _schur_solve(
    g_free: sp.csc_matrix | np.ndarray, inverse_h: np.ndarray, rhs: np.ndarray
) -> np.ndarray | None:
    """lam with G_F diag(1/h_F) G_F^T lam = rhs (G_F: the tight rows over the free dofs, shape
    (t, f), sparse or dense; ``inverse_h`` shape (f,); ``rhs`` shape (t,)); None if the matrix
    is singular, the tight rows being dependent over the free dofs (degenerate)."""
    if isinstance(g_free, np.ndarray):
        if not g_free.any(axis=1).all():
            return None  # a tight row over fixed dofs only: a zero row, singular
        try:
            factor = scipy.linalg.cho_factor((g_free * inverse_h) @ g_free.T, check_finite=False)
        except np.linalg.LinAlgError:  # not positive definite: dependent rows
            return None
        return scipy.linalg.cho_solve(factor, rhs, check_finite=False)
    if (np.diff(g_free.tocsr().indptr) == 0).any():
        # A tight row over fixed dofs only: the Schur complement has a zero row, singular
        # (SuperLU would find so too, after its BLAS printed errors on stdout).
        return None
    schur = (g_free @ sp.diags(inverse_h) @ g_free.T).tocsc()
    try:
        return splu(schur).solve(rhs)
    except RuntimeError:  # singular: tight rows dependent over the free dofs (degenerate)
        return None
