"""The numpy group QP is mink's QP over a scene of just the group's robots: the same velocities
on random packed groups, near walls and joint limits and with binding collision rows; and it
fails where mink's does."""

from __future__ import annotations

import daqp
import mink
import numpy as np
import pytest
from mink_groups import GroupProblems
from safety_cases import SEED
from test_safety_closed_form import random_layout

from masnet_mj.safety import DAMPING, derive_tuning, group_qp, sparse_qp
from masnet_mj.safety.group_qp import GroupQp, GroupQpError
from masnet_mj.safety.groups import pairs_within

HULL = 0.02  # models/robot.xml's hull radius [m]
TUNING = derive_tuning(kp=8.0, kd=5.0, dt=0.02, max_speed=0.1, min_distance=0.005)


def both_qps(n: int) -> tuple[GroupQp, GroupProblems]:
    """The numpy QP and mink's, over n robots in the unit arena (joint ranges [r, 1 - r])."""
    lower, upper = np.full((n, 2), HULL), np.full((n, 2), 1.0 - HULL)
    numpy_qp = GroupQp(
        weight=np.ones((n, 2)),
        damping=DAMPING,
        site_offset=np.zeros((n, 2)),
        lower=lower,
        upper=upper,
        step_limit=np.full((n, 2), TUNING.max_speed * TUNING.dt),
        hull_radius=np.full(n, HULL),
        tuning=TUNING,
    )
    return numpy_qp, GroupProblems(lower, upper, TUNING)


def binding_rows(p: np.ndarray, v: np.ndarray) -> int:
    """How many collision rows hold with equality at velocity v (p, v: shape (k, 2))."""
    pairs = pairs_within(p, 2 * HULL + TUNING.detection_distance)
    offset = p[pairs[:, 1]] - p[pairs[:, 0]]
    distance = np.linalg.norm(offset, axis=1)
    gap = distance - 2 * HULL
    closing = np.einsum("ij,ij->i", offset, v[pairs[:, 0]] - v[pairs[:, 1]]) * TUNING.dt
    room = np.maximum(TUNING.collision_gain / TUNING.dt * (gap - TUNING.min_distance), 0.0)
    in_range = gap < TUNING.detection_distance
    return int(np.sum(in_range & (np.abs(closing / distance - room) < 1e-12)))


@pytest.mark.parametrize(("k", "box"), [(2, 0.1), (5, 0.15), (12, 0.2), (50, 0.5)])
def test_the_numpy_qp_gives_minks_velocities(k: int, box: float) -> None:
    rng = np.random.default_rng([SEED, k])
    numpy_qp, mink_qps = both_qps(k)
    rows = walls = 0
    for trial in range(8):
        p = random_layout(rng, k, box, 0.003)
        if trial % 2:  # against the far walls: the joint ranges' upper ends bind
            p = 1.0 - p
        crossing = p[rng.permutation(k)]
        # Targets past the walls (the joint-range limit binds) or across the group (rows bind).
        targets = crossing + rng.choice([-0.3, 0.0, 0.3], (k, 2)) * (trial % 4 < 2)
        alpha = rng.choice([0.9, 0.5, 0.1], k)
        members = np.arange(k)
        expected = mink_qps.solve(members, p, targets, alpha)
        got = numpy_qp.solve(members, pairs_within(p, 0.2), p, targets, alpha)
        np.testing.assert_allclose(got, expected, rtol=0.0, atol=1e-6)
        rows += binding_rows(p, expected)
        room = np.minimum(p - HULL, 1.0 - HULL - p) * TUNING.configuration_gain / TUNING.dt
        walls += int(np.sum(np.isclose(np.abs(expected), room, rtol=0.0, atol=1e-12)))
    assert rows > 0  # collision rows were active
    assert walls > 0  # so were joint-range limits


def test_a_group_of_a_larger_scene_is_solved_on_its_own_robots() -> None:
    rng = np.random.default_rng(SEED)
    p = random_layout(rng, 30, 0.3, 0.003)
    targets, alpha = p[rng.permutation(30)], np.full(30, 0.9)
    numpy_qp, _ = both_qps(30)
    _, mink_qps = both_qps(30)
    members = np.array([1, 4, 5, 9, 17, 22, 29])
    pairs = pairs_within(p, 0.2)
    inside = pairs[np.isin(pairs, members).all(axis=1)]
    expected = mink_qps.solve(members, p, targets, alpha)
    got = numpy_qp.solve(members, inside, p, targets, alpha)
    np.testing.assert_allclose(got, expected, rtol=0.0, atol=1e-6)


def test_overlapping_hulls_get_minks_rows() -> None:
    p = np.array([[0.50, 0.5], [0.53, 0.5], [0.515, 0.53]])  # 0.03 m < 0.04 m apart
    targets = np.array([[0.6, 0.5], [0.4, 0.5], [0.515, 0.4]])
    numpy_qp, mink_qps = both_qps(3)
    members, alpha = np.arange(3), np.full(3, 0.9)
    expected = mink_qps.solve(members, p, targets, alpha)
    got = numpy_qp.solve(members, pairs_within(p, 0.2), p, targets, alpha)
    np.testing.assert_allclose(got, expected, rtol=0.0, atol=1e-6)


def test_a_robot_beyond_its_joint_range_fails_as_in_mink() -> None:
    p = np.array([[0.5, 0.5], [1.2, 0.5]])  # robot 1 beyond the upper end
    numpy_qp, mink_qps = both_qps(2)
    members, alpha = np.arange(2), np.full(2, 0.9)
    with pytest.raises(mink.NoSolutionFound):
        mink_qps.solve(members, p, p, alpha)
    with pytest.raises(GroupQpError, match=r"^the QP of a group of 2 robots has no solution$"):
        numpy_qp.solve(members, np.zeros((0, 2), dtype=int), p, p, alpha)


def dense_answer(
    monkeypatch: pytest.MonkeyPatch, qp: GroupQp, *args: np.ndarray, primal_tol: float
) -> np.ndarray:
    """The group's velocities from daqp's dense solve whatever the group's size."""
    monkeypatch.setattr(group_qp, "SPARSE_ABOVE", 10**9)
    solve = daqp.solve
    monkeypatch.setattr(
        group_qp.daqp, "solve", lambda *a: solve(*a, primal_tol=primal_tol), raising=True
    )
    try:
        return qp.solve(*args)
    finally:
        monkeypatch.undo()


@pytest.mark.parametrize("polish", ["dense", "sparse"])
def test_a_large_packed_group_solved_sparsely_is_daqps_dense_answer(
    monkeypatch: pytest.MonkeyPatch, polish: str
) -> None:
    k = 80  # above SPARSE_ABOVE: one group of a packed crowd crossing itself
    assert k > group_qp.SPARSE_ABOVE
    assert 2 * k <= sparse_qp.DENSE_POLISH_DOFS  # as shipped, its polish is dense
    if polish == "sparse":
        monkeypatch.setattr(sparse_qp, "DENSE_POLISH_DOFS", 0)
    rng = np.random.default_rng(SEED)
    p = random_layout(rng, k, 0.6, 0.003) + 0.2
    targets, alpha = p[rng.permutation(k)], rng.choice([0.9, 0.5, 0.1], k)
    numpy_qp, _ = both_qps(k)
    args = (np.arange(k), pairs_within(p, 0.2), p, targets, alpha)
    got = numpy_qp.solve(*args)
    # daqp stops within its primal tolerance (1e-6 m of dq by default, up to ~1e-4 m/s here);
    # tightened, it gives the unique optimum, which the sparse path's polish reaches.
    expected = dense_answer(monkeypatch, numpy_qp, *args, primal_tol=1e-12)
    np.testing.assert_allclose(got, expected, rtol=0.0, atol=1e-9)
    assert binding_rows(p, expected) > 20
    default = dense_answer(monkeypatch, numpy_qp, *args, primal_tol=1e-6)
    np.testing.assert_allclose(got, default, rtol=0.0, atol=1e-3)
