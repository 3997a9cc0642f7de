"""The sparse solve's exact polish, sparse and dense: degenerate active sets are refused before
factorising."""

import numpy as np
import pytest
import scipy.sparse as sp

from masnet_mj.safety import sparse_qp


@pytest.mark.parametrize("dense", [False, True])
def test_a_tight_row_over_fixed_dofs_only_is_refused_without_factorising(
    monkeypatch: pytest.MonkeyPatch, dense: bool
) -> None:
    # Row 0 couples dofs 0 and 1, both held at a bound: its Schur row is zero. SuperLU would
    # call it singular only after its BLAS printed errors on stdout; it is not called at all,
    # nor the dense path's Cholesky.
    def no_factorisation(*args: object, **kwargs: object) -> None:
        raise AssertionError("a singular Schur complement factorised")

    monkeypatch.setattr(sparse_qp, "splu", no_factorisation)
    monkeypatch.setattr(sparse_qp.scipy.linalg, "cho_factor", no_factorisation)
    matrix = np.array([[1.0, -1.0, 0.0], [0.0, 1.0, 1.0]])
    rows = matrix if dense else sp.csc_matrix(matrix)
    h, c = np.ones(3), np.zeros(3)
    lo, hi = -np.ones(3), np.ones(3)
    at_lo = np.array([True, False, False])
    at_hi = np.array([False, True, False])
    tight = np.array([True, False])
    assert (
        sparse_qp._equality_solution(h, c, rows, np.zeros(2), lo, hi, at_lo, at_hi, tight) is None
    )


@pytest.mark.parametrize("dense_polish_dofs", [0, sparse_qp.DENSE_POLISH_DOFS])
def test_the_polish_solves_a_small_qp_exactly(
    monkeypatch: pytest.MonkeyPatch, dense_polish_dofs: int
) -> None:
    # min |x - (1, 1)|^2 / 2 subject to x0 + x1 <= 1, x in [-2, 2]^2: x = (0.5, 0.5).
    monkeypatch.setattr(sparse_qp, "DENSE_POLISH_DOFS", dense_polish_dofs)
    rows = sp.csc_matrix(np.array([[1.0, 1.0]]))
    x = sparse_qp.solve_sparse(
        np.ones(2), -np.ones(2), rows, np.array([1.0]), -2 * np.ones(2), 2 * np.ones(2)
    )
    assert x is not None
    np.testing.assert_allclose(x, [0.5, 0.5], rtol=0, atol=1e-12)
