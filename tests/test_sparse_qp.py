"""The sparse solve's exact polish: degenerate active sets are refused before factorising."""

import numpy as np
import pytest
import scipy.sparse as sp

from masnet_mj.safety import sparse_qp


def test_a_tight_row_over_fixed_dofs_only_is_refused_without_factorising(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    # Row 0 couples dofs 0 and 1, both held at a bound: its Schur row is zero. SuperLU would
    # call it singular only after its BLAS printed errors on stdout; it is not called at all.
    def no_factorisation(*args: object, **kwargs: object) -> None:
        raise AssertionError("splu called on a singular Schur complement")

    monkeypatch.setattr(sparse_qp, "splu", no_factorisation)
    rows = sp.csc_matrix(np.array([[1.0, -1.0, 0.0], [0.0, 1.0, 1.0]]))
    h, c = np.ones(3), np.zeros(3)
    lo, hi = -np.ones(3), np.ones(3)
    at_lo = np.array([True, False, False])
    at_hi = np.array([False, True, False])
    tight = np.array([True, False])
    assert (
        sparse_qp._equality_solution(h, c, rows, np.zeros(2), lo, hi, at_lo, at_hi, tight) is None
    )


def test_the_polish_solves_a_small_qp_exactly() -> None:
    # min |x - (1, 1)|^2 / 2 subject to x0 + x1 <= 1, x in [-2, 2]^2: x = (0.5, 0.5).
    rows = sp.csc_matrix(np.array([[1.0, 1.0]]))
    x = sparse_qp.solve_sparse(
        np.ones(2), -np.ones(2), rows, np.array([1.0]), -2 * np.ones(2), 2 * np.ones(2)
    )
    assert x is not None
    np.testing.assert_allclose(x, [0.5, 0.5], rtol=0, atol=1e-12)
