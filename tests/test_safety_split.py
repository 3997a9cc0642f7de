"""``safety.coupling = "split"``: every pair's row holds, each robot's step is the optimum of its
own QP with its halves of the rows, the answer is the joint one when no row binds, a squeezed
robot is solved jointly with its neighbours, and a run keeps every robot clear."""

from __future__ import annotations

from itertools import combinations

import daqp
import mujoco
import numpy as np
import pytest
from safety_cases import SCENARIOS, SEED, mink_scenario, mink_world, tuned_layer
from test_safety_closed_form import random_layout

from masnet_mj import safety
from masnet_mj.exceptions import MasnetError
from masnet_mj.safety import MinkSafety
from masnet_mj.safety import split as split_path
from masnet_mj.safety.split import (
    _first_shares,
    _kept_points,
    _row_bounds,
    _row_owners,
    _shares_of_use,
)
from masnet_mj.scenario import ROBOT_RADIUS, load_scenario
from masnet_mj.simulation import Simulation

HULL = 2 * ROBOT_RADIUS


def layer(positions: np.ndarray, coupling: str = "split") -> MinkSafety:
    world = mink_world(mink_scenario(positions.tolist()))
    return tuned_layer(world, coupling=coupling)


def pair_rows(split: MinkSafety, p: np.ndarray) -> list[tuple[int, int, np.ndarray, float]]:
    """mink's collision rows n . (dq_a - dq_b) <= bound, from the tuning, pair by pair."""
    tuning, rows = split.tuning, []
    for a, b in combinations(range(len(p)), 2):
        distance = float(np.linalg.norm(p[b] - p[a]))
        gap = distance - HULL
        if gap < tuning.detection_distance:
            scale = tuning.collision_gain / tuning.dt
            bound = scale * (gap - tuning.min_distance) if gap >= 0.0 else 0.0
            rows.append((a, b, (p[b] - p[a]) / distance, bound))
    return rows


def assert_rows_hold(split: MinkSafety, p: np.ndarray, v: np.ndarray) -> int:
    """Every pair's row holds for the steps v dt; returns how many rows bind (within 1e-9)."""
    step, tight = v * split.dt, 0
    for a, b, normal, bound in pair_rows(split, p):
        closing = float(normal @ (step[a] - step[b]))
        assert closing <= bound + 1e-12, (a, b, closing, bound)
        tight += closing > bound - 1e-9
    return tight


def own_qp_step(
    split: MinkSafety, p: np.ndarray, targets: np.ndarray, alpha: np.ndarray, i: int,
    rows: list[tuple[np.ndarray, float]],
) -> np.ndarray:  # fmt: skip
    """Robot i's own 2-dof QP (its task, its box, these rows n . dq <= c), by daqp."""
    assert split.grouped_solver is not None
    separable = split.grouped_solver.separable
    lo, hi = separable.box(p)
    h = separable.weight[i] + safety.DAMPING
    c = -separable.weight[i] * alpha[i] * (targets[i] - p[i] - separable.site_offset[i])
    g = np.array([r[0] for r in rows]).reshape(-1, 2)
    ub = np.concatenate([hi[i], [r[1] for r in rows]])
    lb = np.concatenate([lo[i], np.full(len(rows), -1e30)])
    x, _, flag, _ = daqp.solve(np.diag(h), c, g, ub, lb, np.zeros(len(ub), np.intc))
    assert flag > 0
    return np.asarray(x)


@pytest.mark.parametrize(("n", "box", "gap"), [(12, 0.2, 0.005), (60, 0.4, 0.002), (40, 0.3, 0.0)])
def test_split_steps_meet_every_pair_row_and_round_one_is_each_robots_own_optimum(
    n: int, box: float, gap: float, monkeypatch: pytest.MonkeyPatch
) -> None:
    rng = np.random.default_rng([SEED, n])
    tight = 0
    for _ in range(3):
        p = random_layout(rng, n, box, gap)
        targets = p[rng.permutation(n)]
        gains = rng.choice([1.0, 0.8, 0.3], n)
        ref = layer(p).filter(p, np.zeros_like(p), targets, gains)  # every round
        assert not ref.failed
        tight += assert_rows_hold(layer(p), p, ref.velocities)
        # One round: each robot's step is the optimum of its own QP with its first shares,
        # c = clip((b + n . (s_a + s_b)) / 2, 0, b), s the steps alone (the closed form's).
        monkeypatch.setattr(split_path, "ROUNDS", 1)
        split = layer(p)
        first = split.filter(p, np.zeros_like(p), targets, gains)
        monkeypatch.undo()
        assert split.split_solver is not None
        if split.split_solver.squeezed:
            continue  # the joint fallback's robots: checked in their own test
        assert split.grouped_solver is not None
        alpha = split.approach_fraction(gains)
        alone, _ = split.grouped_solver.separable.steps(p, targets, alpha)
        own: list[list[tuple[np.ndarray, float]]] = [[] for _ in range(n)]
        for a, b, normal, bound in pair_rows(split, p):
            share = 0.5 * (bound + normal @ (alone[a] + alone[b]))
            share = min(max(share, 0.0), bound) if bound >= 0.0 else 0.5 * bound
            own[a].append((normal, share))
            own[b].append((-normal, bound - share))
        for i in range(n):
            expected = own_qp_step(split, p, targets, alpha, i, own[i])
            np.testing.assert_allclose(first.velocities[i] * split.dt, expected, atol=1e-10)
    assert tight > 0  # shares bound somewhere: the split QPs did work


def test_each_round_lowers_no_robots_cost(monkeypatch: pytest.MonkeyPatch) -> None:
    # A robot's step of one round meets its shares of the next (it keeps what it used), so its
    # own cost cannot rise from round to round; some robots' falls.
    rng = np.random.default_rng(3)
    p = random_layout(rng, 60, 0.4, 0.006)  # gaps above min_distance: nobody is squeezed
    targets, gains = p + rng.normal(0.0, 0.05, p.shape), np.ones(60)
    steps = []
    for rounds in (1, 2, 3):
        monkeypatch.setattr(split_path, "ROUNDS", rounds)
        split = layer(p)
        steps.append(split.filter(p, np.zeros_like(p), targets, gains).velocities * split.dt)
        assert split.split_solver is not None and split.split_solver.squeezed == 0
    assert split.grouped_solver is not None
    separable = split.grouped_solver.separable
    alpha = split.approach_fraction(gains)
    goal = separable.task_scale * alpha[:, None] * (targets - p - separable.site_offset)
    cost = [np.sum((separable.weight + safety.DAMPING) * (x - goal) ** 2, axis=1) for x in steps]
    assert np.all(cost[1] <= cost[0] + 1e-15) and np.all(cost[2] <= cost[1] + 1e-15)
    assert np.sum(cost[2] < cost[0] - 1e-12) > 0


def test_split_is_the_joint_optimum_where_no_row_binds() -> None:
    rng = np.random.default_rng(7)
    p = random_layout(rng, 30, 0.9, 0.06)  # apart: targets a few mm away bind nothing
    targets = p + rng.normal(0.0, 0.003, p.shape)
    a = layer(p).filter(p, np.zeros_like(p), targets, np.ones(30))
    b = layer(p, "joint").filter(p, np.zeros_like(p), targets, np.ones(30))
    np.testing.assert_array_equal(a.velocities, b.velocities)


def test_split_is_more_cautious_than_the_joint_optimum_never_less_safe() -> None:
    # Two robots heading at each other: jointly each closes up to the row's bound with the
    # other; split, each keeps half of it, so together they close exactly the bound.
    p = np.array([[0.40, 0.5], [0.46, 0.5]])
    targets = np.array([[0.50, 0.5], [0.36, 0.5]])
    split = layer(p)
    ref = split.filter(p, np.zeros_like(p), targets, np.ones(2))
    joint = layer(p, "joint").filter(p, np.zeros_like(p), targets, np.ones(2))
    assert (split.fast_solves, split.qp_solves) == (0, 1)  # the tick took the split's QPs
    ((_, _, normal, bound),) = pair_rows(split, p)
    closing = float(normal @ (ref.velocities[0] - ref.velocities[1])) * split.dt
    assert closing == pytest.approx(bound, abs=1e-12)
    np.testing.assert_allclose(ref.velocities[0], -ref.velocities[1], atol=1e-12)
    joint_closing = float(normal @ (joint.velocities[0] - joint.velocities[1])) * split.dt
    assert joint_closing == pytest.approx(bound, abs=1e-9)  # the same room, shared alike here


def test_the_two_shares_of_a_row_sum_to_it_and_a_robot_keeps_what_it_used() -> None:
    rng = np.random.default_rng(11)
    n = 40
    pairs = np.sort(rng.choice(n, (200, 2), replace=True), axis=1)
    pairs = pairs[pairs[:, 0] != pairs[:, 1]]
    r = len(pairs)
    angle = rng.uniform(0.0, 2 * np.pi, r)
    normal = np.stack([np.cos(angle), np.sin(angle)], axis=1)
    bound = rng.uniform(-1e-4, 2e-3, r)
    intent = rng.uniform(-2e-3, 2e-3, (n, 2))
    steered = np.ones(n, dtype=bool)
    zero = np.zeros((r, 2))
    mine = _first_shares(normal, bound, intent[pairs[:, 0]], intent[pairs[:, 1]], zero, zero)
    owner, row_normal = _row_owners(pairs, normal, steered)
    row_bound = _row_bounds(pairs, normal, bound, steered, intent, mine)
    np.testing.assert_array_equal(owner, pairs.T.ravel())
    np.testing.assert_array_equal(row_normal, np.concatenate([normal, -normal]))
    np.testing.assert_allclose(row_bound[:r] + row_bound[r:], bound, rtol=0.0, atol=1e-18)
    parting = bound < 0.0
    assert parting.any() and (~parting).any()
    np.testing.assert_array_equal(mine[parting], 0.5 * bound[parting])  # halves when parting
    assert np.all(row_bound[:r][~parting] >= 0.0) and np.all(row_bound[r:][~parting] >= 0.0)
    # Steps meeting their shares (here: the shares' own vertices) keep what they used.
    step = np.zeros((n, 2))
    later = _shares_of_use(pairs, normal, bound, step, mine, np.ones(r, dtype=bool))
    np.testing.assert_allclose(later, 0.5 * bound, atol=1e-18)  # at rest: half of the room
    used = np.einsum("ij,ij->i", normal, intent[pairs[:, 0]])
    kept = _shares_of_use(pairs, normal, bound, intent, mine, ~parting)
    used_b = -np.einsum("ij,ij->i", normal, intent[pairs[:, 1]])
    fits = ~parting & (used + used_b <= bound)
    assert fits.any()
    assert np.all(kept[fits] >= used[fits]) and np.all(bound[fits] - kept[fits] >= used_b[fits])
    np.testing.assert_array_equal(kept[parting], mine[parting])  # not shared: unchanged


def test_a_kept_point_is_the_first_of_intent_last_step_and_rest_that_breaks_no_row() -> None:
    # Robots 0 and 1 intend to close on each other by more than their row allows, but their
    # last steps did not; robot 2 heads away from robot 1; robot 3 is alone.
    pairs = np.array([[0, 1], [1, 2]])
    normal = np.array([[1.0, 0.0], [1.0, 0.0]])
    bound = np.array([1e-4, 1e-4])
    intent = np.array([[1e-3, 0.0], [-1e-3, 0.0], [1e-3, 0.0], [5e-4, 5e-4]])
    last = np.array([[4e-5, 0.0], [-4e-5, 0.0], [0.0, 0.0], [0.0, 0.0]])
    box = -np.full((4, 2), 2e-3), np.full((4, 2), 2e-3)
    steered = active = np.ones(4, dtype=bool)
    point = _kept_points(pairs, normal, bound, steered, intent, last, active, *box)
    np.testing.assert_array_equal(point, [last[0], last[1], intent[2], intent[3]])
    closing = np.einsum("ij,ij->i", normal, point[pairs[:, 0]] - point[pairs[:, 1]])
    assert np.all(closing <= bound)
    # A last step outside today's box (a wall came within a step) is not kept: at rest.
    narrow = -np.full((4, 2), 3e-5), np.full((4, 2), 3e-5)
    point = _kept_points(pairs, normal, bound, steered, intent, last, active, *narrow)
    np.testing.assert_array_equal(point[:2], np.zeros((2, 2)))
    # A coasting robot's point is its given step, whatever it breaks; its partner yields.
    coasting = np.array([True, False, False, False])
    point = _kept_points(pairs, normal, bound, ~coasting, intent, last, ~coasting, *box)
    np.testing.assert_array_equal(point[0], intent[0])
    np.testing.assert_array_equal(point[1], np.zeros(2))


def test_a_follower_keeps_pace_with_a_leader_that_moves_away(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    # Robot 1 leads to the right, slower than robot 0, which follows 20 mm behind (a gap within
    # detection distance): their row binds at the steps alone.
    p = np.array([[0.40, 0.5], [0.46, 0.5]])
    targets = np.array([[0.90, 0.5], [0.4725, 0.5]])
    split = layer(p)
    ((_, _, _, bound),) = pair_rows(split, p)
    ref = split.filter(p, np.zeros_like(p), targets, np.ones(2))
    assert_rows_hold(split, p, ref.velocities)
    # Standing still, robot 1 would leave robot 0 the row's room; moving away, more.
    assert ref.velocities[1, 0] > 0.0
    assert ref.velocities[0, 0] * split.dt > bound * 1.5
    monkeypatch.setattr(split_path, "ROUNDS", 1)
    once = layer(p).filter(p, np.zeros_like(p), targets, np.ones(2))
    assert once.velocities[0, 0] * split.dt == pytest.approx(bound, abs=1e-15)  # clipped to b
    # The next tick starts from the steps it took: the follower keeps at least its pace.
    monkeypatch.undo()
    later = split.filter(p, np.zeros_like(p), targets, np.ones(2))
    assert later.velocities[0, 0] > ref.velocities[0, 0] + 1e-6
    assert_rows_hold(split, p, later.velocities)
    split.reset()  # a new run starts from rest
    again = split.filter(p, np.zeros_like(p), targets, np.ones(2))
    np.testing.assert_array_equal(again.velocities, ref.velocities)


def test_robots_whose_rows_hold_at_their_own_steps_take_them() -> None:
    # Two convoys: in one (0, 1) both robots head right at full speed, so their row holds at
    # the steps alone; in the other (2, 3) the follower is faster, so it binds.
    p = np.array([[0.20, 0.3], [0.26, 0.3], [0.20, 0.7], [0.26, 0.7]])
    targets = np.array([[0.90, 0.3], [0.96, 0.3], [0.90, 0.7], [0.2725, 0.7]])
    split = layer(p)
    ref = split.filter(p, np.zeros_like(p), targets, np.ones(4))
    alone = layer(p[:2]).filter(p[:2], np.zeros((2, 2)), targets[:2], np.ones(2))
    np.testing.assert_array_equal(ref.velocities[:2], alone.velocities)
    np.testing.assert_allclose(ref.velocities[:2], [[0.1, 0.0], [0.1, 0.0]], atol=1e-12)
    assert ref.velocities[2, 0] < 0.1  # held back by its share
    assert_rows_hold(split, p, ref.velocities)


def test_a_squeezed_robot_is_solved_jointly_with_its_neighbours() -> None:
    # The middle robot is within the minimum distance of both: its halves ask it to move away
    # from each, both ways at once along x, which no step does. Jointly the outer two make room.
    gap = 0.002  # < min_distance
    p = np.array([[0.40, 0.5], [0.40 + HULL + gap, 0.5], [0.40 + 2 * (HULL + gap), 0.5]])
    p = np.vstack([p, [[0.8, 0.8]]])  # and one far away, untouched
    split = layer(p)
    ref = split.filter(p, np.zeros_like(p), p.copy(), np.ones(4))
    assert split.split_solver is not None and split.split_solver.squeezed == 1
    assert split.split_solver.joint_solves == 1
    assert not ref.failed
    assert assert_rows_hold(split, p, ref.velocities) >= 2
    assert ref.velocities[0, 0] < 0.0 < ref.velocities[2, 0]  # the outer two part
    np.testing.assert_array_equal(ref.velocities[3], np.zeros(2))


def test_beside_a_coasting_robot_the_steered_one_keeps_the_whole_row() -> None:
    # Robot 1 coasts toward robot 0 at 0.05 m/s; robot 0 wants to stay. The row with the
    # coaster's given step must hold, so robot 0 backs off.
    p = np.array([[0.40, 0.5], [0.45, 0.5]])
    split = layer(p)
    split.drive(np.array([True, False]))
    velocities = np.array([[0.0, 0.0], [-0.05, 0.0]])
    ref = split.filter(p, velocities, p.copy(), np.ones(2))
    ((_, _, normal, bound),) = pair_rows(split, p)
    coast = velocities[1] * split.dt
    closing = float(normal @ (ref.velocities[0] * split.dt - coast))
    assert closing == pytest.approx(bound, abs=1e-12)  # the whole row, not half of it
    assert ref.velocities[0, 0] < 0.0


def test_a_removed_robot_keeps_no_row() -> None:
    p = np.array([[0.40, 0.5], [0.46, 0.5]])
    targets = np.array([[0.50, 0.5], [0.46, 0.5]])
    split = layer(p)
    split.remove(1)
    ref = split.filter(p, np.zeros_like(p), targets, np.ones(2))
    alone = layer(p[:1]).filter(p[:1], np.zeros((1, 2)), targets[:1], np.ones(1))
    np.testing.assert_array_equal(ref.velocities[0], alone.velocities[0])


def test_split_needs_the_closed_forms_scene() -> None:
    world = mink_world(mink_scenario([[0.3, 0.3], [0.6, 0.6]]))
    world.model.geom_type[world.hull_geom_ids] = mujoco.mjtGeom.mjGEOM_BOX  # not spheres
    with pytest.raises(MasnetError, match=r"^safety.coupling = 'split' needs robots"):
        tuned_layer(world, coupling="split")


@pytest.mark.parametrize("n", [12, 80])
def test_a_packed_split_run_keeps_every_robot_clear_and_balances(n: int) -> None:
    box = "[[0, 0], [0.25, 0.25]]" if n == 12 else "[[0, 0], [0.6, 0.6]]"
    scenario = load_scenario(
        SCENARIOS / "paper-static-consensus.toml",
        [f"robots.count={n}", f"robots.start_box={box}", 'safety.coupling="split"'],
        duration=4.0 if n == 12 else 1.5,
    )
    sim = Simulation(scenario)
    result = sim.run()
    assert isinstance(sim.safety, MinkSafety) and sim.safety.coupling == "split"
    assert result.extra["robot_contacts"] == 0
    assert result.summary()["min_pair_distance"] >= HULL + 0.5 * scenario.safety.min_distance
    assert result.h1[-1] < 0.5 * result.h1[0]  # the crowd spreads over the field
