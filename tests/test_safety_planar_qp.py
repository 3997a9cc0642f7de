"""Many two-dimensional QPs at once: each optimum equals daqp's on the same problem, infeasible
problems are found, and neither unused row slots nor the rows' order change an answer."""

from __future__ import annotations

import daqp
import numpy as np
import pytest

from masnet_mj.safety.planar_qp import PlanarSolution, solve_planar


def random_problems(
    rng: np.random.Generator, m: int, k: int, lowest_bound: float
) -> tuple[np.ndarray, ...]:
    """m problems of up to k rows each (the rest unused), bounds from ``lowest_bound`` to 0.5."""
    target = rng.normal(size=(m, 2))
    metric = rng.uniform(0.2, 3.0, (m, 2))
    lo, hi = -rng.uniform(0.1, 1.0, (m, 2)), rng.uniform(0.1, 1.0, (m, 2))
    angle = rng.uniform(0.0, 2 * np.pi, (m, k))
    normals = np.stack([np.cos(angle), np.sin(angle)], axis=-1)
    bounds = rng.uniform(lowest_bound, 0.5, (m, k))
    used = rng.integers(0, k + 1, m)
    unused = np.arange(k)[None, :] >= used[:, None]
    normals[unused], bounds[unused] = 0.0, np.inf
    return target, metric, lo, hi, normals, bounds


def daqp_optimum(problem: tuple[np.ndarray, ...], i: int) -> np.ndarray | None:
    target, metric, lo, hi, normals, bounds = (array[i] for array in problem)
    rows = np.isfinite(bounds)
    a, b = normals[rows], bounds[rows]
    x, _, exitflag, _ = daqp.solve(
        np.diag(metric),
        -metric * target,
        a,
        np.concatenate([hi, b]),
        np.concatenate([lo, np.full(len(b), -1e30)]),
        np.zeros(2 + len(b), dtype=np.intc),
    )
    return np.asarray(x) if exitflag > 0 else None


@pytest.mark.parametrize(("k", "lowest_bound"), [(3, 0.0), (8, -0.3), (16, -0.05)])
def test_each_optimum_is_daqps(k: int, lowest_bound: float) -> None:
    rng = np.random.default_rng(k)
    problem = random_problems(rng, 600, k, lowest_bound)
    solution = solve_planar(*problem)
    infeasible = 0
    for i in range(600):
        expected = daqp_optimum(problem, i)
        assert solution.feasible[i] == (expected is not None), i
        if expected is None:
            infeasible += 1
        else:
            np.testing.assert_allclose(solution.x[i], expected, rtol=0.0, atol=1e-9)
    # Bounds at or above zero keep x = 0 feasible; below, some problems have no solution.
    assert (infeasible == 0) == (lowest_bound == 0.0)


def test_an_optimum_meets_its_rows_and_box_and_satisfies_the_kkt_conditions() -> None:
    rng = np.random.default_rng(5)
    target, _, lo, hi, normals, bounds = problem = random_problems(rng, 400, 10, 0.0)
    x, feasible = solve_planar(*problem)
    assert feasible.all()
    assert np.all(x >= lo - 1e-13) and np.all(x <= hi + 1e-13)
    assert np.all(np.einsum("irk,ik->ir", normals, x) <= bounds + 1e-13)
    # No feasible direction of descent: moving toward the target leaves the feasible set or
    # does not lower the cost (x is the projection in the metric, so x = target iff no row or
    # box side is active).
    active = np.einsum("irk,ik->ir", normals, x) >= bounds - 1e-12
    on_box = (x <= lo + 1e-12) | (x >= hi - 1e-12)
    free = ~active.any(axis=1) & ~on_box.any(axis=1)
    np.testing.assert_allclose(x[free], target[free], rtol=0.0, atol=1e-12)


def test_the_box_alone_gives_the_clipped_target() -> None:
    rng = np.random.default_rng(1)
    target, metric, lo, hi = (
        rng.normal(size=(50, 2)),
        np.ones((50, 2)),
        -np.ones((50, 2)) / 3,
        (np.ones((50, 2)) / 3),
    )
    solution = solve_planar(target, metric, lo, hi, np.zeros((50, 0, 2)), np.zeros((50, 0)))
    np.testing.assert_array_equal(solution.x, np.clip(target, lo, hi))
    assert solution.feasible.all()


def test_unused_slots_and_the_rows_order_do_not_change_an_optimum() -> None:
    rng = np.random.default_rng(2)
    target, metric, lo, hi, normals, bounds = random_problems(rng, 300, 6, -0.1)
    base = solve_planar(target, metric, lo, hi, normals, bounds)
    order = rng.permutation(6)
    padded_normals = np.concatenate([normals[:, order], np.zeros((300, 3, 2))], axis=1)
    padded_bounds = np.concatenate([bounds[:, order], np.full((300, 3), np.inf)], axis=1)
    other = solve_planar(target, metric, lo, hi, padded_normals, padded_bounds)
    np.testing.assert_array_equal(other.feasible, base.feasible)
    np.testing.assert_allclose(other.x[base.feasible], base.x[base.feasible], atol=1e-12)


def test_two_opposed_rows_that_leave_no_room_are_infeasible() -> None:
    # x0 <= -0.1 and -x0 <= -0.1 (x0 >= 0.1): no x; a parallel row met nowhere on the line.
    normals = np.array([[[1.0, 0.0], [-1.0, 0.0]]])
    bounds = np.array([[-0.1, -0.1]])
    box = np.array([[-1.0, -1.0]]), np.array([[1.0, 1.0]])
    solution = solve_planar(np.zeros((1, 2)), np.ones((1, 2)), *box, normals, bounds)
    assert isinstance(solution, PlanarSolution)
    assert not solution.feasible[0]
    # Just room for x0 = -0.1 ... 0.1 once the second row allows it: the optimum is at 0.
    solution = solve_planar(np.zeros((1, 2)), np.ones((1, 2)), *box, normals, -bounds)
    assert solution.feasible[0]
    np.testing.assert_array_equal(solution.x, np.zeros((1, 2)))
