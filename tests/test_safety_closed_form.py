"""The closed-form step is the QP's own answer whenever no collision row binds, and only then:
on random configurations and at every tick of a real run."""

from __future__ import annotations

import dataclasses
from typing import Any

import mink
import numpy as np
import pytest
from safety_cases import HULL_DIAMETER, SCENARIOS, SEED, mink_filter, mink_scenario, mink_world

from masnet_mj import safety
from masnet_mj.safety import SeparableStep, Tuning, derive_tuning
from masnet_mj.scenario import ROBOT_RADIUS, load_scenario
from masnet_mj.simulation import Simulation, make_reference_filter
from masnet_mj.world import robot_prefix

# --------------------------------------------------------------------------------------------
# The closed form: the QP's own answer whenever no collision row binds, and only then.


def random_layout(rng: np.random.Generator, n: int, box: float, gap: float) -> np.ndarray:
    """n centres in [0.02, 0.02 + box]^2, every two at least HULL_DIAMETER + gap apart."""
    positions: list[np.ndarray] = []
    while len(positions) < n:
        c = rng.uniform(0.02, 0.02 + box, 2)
        if all(np.linalg.norm(c - q) >= HULL_DIAMETER + gap for q in positions):
            positions.append(c)
    return np.array(positions)


def both_ways(
    layer: safety.MinkSafety, p: np.ndarray, targets: np.ndarray, gains: np.ndarray
) -> tuple[safety.Reference, safety.Reference, bool]:
    """The reference with the fast path, the QP's, and whether the fast path was taken."""
    layer.solver = "closed-form"
    before = layer.fast_solves
    fast = layer.filter(p, np.zeros_like(p), targets, gains)
    taken = layer.fast_solves == before + 1
    layer.solver = "qp"
    qp = layer.filter(p, np.zeros_like(p), targets, gains)
    layer.solver = "closed-form"
    return fast, qp, taken


def layout_case(case: str, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Positions and targets of one random configuration of a kind. Shapes (n, 2) [m]."""
    lo, hi = ROBOT_RADIUS, 1.0 - ROBOT_RADIUS
    if case == "far-apart":  # every pair beyond the detection distance, near targets
        p = random_layout(rng, 6, 0.96, 0.2)
        return p, p + rng.normal(0.0, 0.01, p.shape)
    if case == "near-walls":  # each on a wall (some just beyond its range), target beyond it
        while True:
            p = random_layout(rng, 6, 0.96, 0.0)
            targets = rng.uniform(0.0, 1.0, p.shape)
            axis = rng.integers(0, 2, len(p))
            rows = np.arange(len(p))
            upper_side = p[rows, axis] > 0.5
            offset = rng.uniform(-1e-4, 0.01, len(p))
            p[rows, axis] = np.where(upper_side, hi - offset, lo + offset)
            targets[rows, axis] = np.where(upper_side, 1.2, -0.2)
            centre_distance = np.linalg.norm(p[:, None] - p[None], axis=-1) + np.eye(len(p))
            if centre_distance.min() > 0.12:  # beyond the detection distance: a wall case only
                return p, targets
    if case == "speed-cap":  # far targets: the velocity box binds, pairs out of range
        p = random_layout(rng, 6, 0.96, 0.2)
        return p, rng.uniform(0.0, 1.0, p.shape)
    if case == "packed":  # the paper's start box: pairs in range, targets pulling them together
        p = random_layout(rng, 8, 0.2, 0.005)
        return p, p[rng.permutation(len(p))]
    if case == "packed-gentle":  # pairs in range, small moves: rows checked, most not binding
        p = random_layout(rng, 8, 0.2, 0.005)
        return p, p + rng.normal(0.0, 0.001, p.shape)
    if case == "within-min-distance":  # gaps down to 0.5 mm: rows that ask pairs to part
        p = random_layout(rng, 8, 0.15, 0.0005)
        return p, p + rng.normal(0.0, 0.01, p.shape)
    raise AssertionError(case)


@pytest.mark.parametrize(
    "case",
    ["far-apart", "near-walls", "speed-cap", "packed", "packed-gentle", "within-min-distance"],
)
def test_fast_path_equals_the_qp(case: str) -> None:
    rng = np.random.default_rng([SEED, 4])
    taken = 0
    trials = 40
    for _ in range(trials):
        p, targets = layout_case(case, rng)
        layer = mink_filter(mink_scenario(np.clip(p, 0.02, 0.98).tolist()))
        gains = rng.choice([1.0, 0.8, 0.3], len(p))
        fast, qp, fast_taken = both_ways(layer, p, targets, gains)
        assert fast.failed == qp.failed
        np.testing.assert_allclose(fast.velocities, qp.velocities, rtol=0.0, atol=1e-8)
        np.testing.assert_allclose(fast.positions, qp.positions, rtol=0.0, atol=1e-8 * layer.dt)
        taken += fast_taken
    if case == "packed":
        # Targets across the pack bind collision rows nearly always: the QP must answer.
        assert taken < trials // 2
    elif case == "packed-gentle":
        # Rows in range are evaluated, and both outcomes occur.
        assert 0 < taken < trials
    elif case == "within-min-distance":
        # Rows within the minimum distance ask the pairs to part: the QP answers.
        assert taken < trials // 2
    else:
        assert taken == trials


def test_fast_path_is_refused_where_a_collision_row_binds() -> None:
    p = np.array([[0.40, 0.5], [0.46, 0.5]])
    layer = mink_filter(mink_scenario(p.tolist()))
    fast, qp, taken = both_ways(layer, p, p[::-1].copy(), np.ones(2))
    assert not taken
    assert layer.qp_solves == 2
    # The relaxed optimum (each robot at the speed cap toward the other) is not what the QP
    # gives: the row binds, and the reference closes only as the gap allows.
    assert qp.velocities[0, 0] - qp.velocities[1, 0] < 2 * 0.1 - 1e-3
    np.testing.assert_allclose(fast.velocities, qp.velocities, atol=1e-8)


def test_every_reference_of_a_run_is_the_qps() -> None:
    scenario = load_scenario(SCENARIOS / "paper-static-consensus.toml", duration=8.0)
    sim = Simulation(scenario)
    layer = sim.safety
    assert isinstance(layer, safety.MinkSafety)
    check = make_reference_filter(scenario, sim.world)
    assert isinstance(check, safety.MinkSafety)
    check.solver = "qp"
    differences: list[float] = []

    def compare(state: Any) -> None:
        if state.final:
            return
        qp = check.filter(
            state.positions, state.velocities, state.targets.positions, state.targets.gains
        )
        assert qp.failed == state.reference.failed
        differences.append(float(np.max(np.abs(qp.velocities - state.reference.velocities))))

    sim.run(observers=[compare])
    assert len(differences) == scenario.n_ticks
    assert max(differences) <= 1e-8
    # Both branches ran: rows bind in the packed start, not once the robots have spread.
    assert layer.fast_solves > 0 and layer.qp_solves > 0
    assert layer.fast_solves + layer.qp_solves == scenario.n_ticks + 1  # the final state too


# --------------------------------------------------------------------------------------------
# Built from explicit arguments, without a layer.

SHIPPED_TUNING = derive_tuning(kp=8.0, kd=5.0, dt=0.02, max_speed=0.1, min_distance=0.005)


def two_robots(tuning: Tuning) -> SeparableStep:
    """Two robots in the unit arena, centre site on the joints, unit task weights."""
    return SeparableStep(
        site_offset=np.zeros((2, 2)),
        weight=np.ones((2, 2)),
        lower=np.full((2, 2), ROBOT_RADIUS),
        upper=np.full((2, 2), 1.0 - ROBOT_RADIUS),
        step_limit=np.full((2, 2), tuning.max_speed * tuning.dt),
        pairs=np.array([[0, 1]]),
        radius_sum=np.array([HULL_DIAMETER]),
        tuning=tuning,
    )


def test_closed_form_is_the_clipped_task_step_when_no_row_binds() -> None:
    t = SHIPPED_TUNING
    p = np.array([[0.2, 0.2], [0.8, 0.8]])
    targets = p + np.array([[0.001, -0.002], [-0.5, 0.0]])
    alpha = t.approach_fraction(np.array([1.0, 0.3]))
    v = two_robots(t).solve(p, targets, alpha)
    assert v is not None
    step = np.clip(alpha[:, None] * (targets - p), -t.max_speed * t.dt, t.max_speed * t.dt)
    np.testing.assert_allclose(v, step / t.dt, rtol=1e-11, atol=0.0)
    assert v[1, 0] == -t.max_speed  # the far target: the speed cap binds


def test_closed_form_refuses_a_binding_row_but_lets_the_pair_part() -> None:
    t = SHIPPED_TUNING
    step = two_robots(t)
    p = np.array([[0.40, 0.5], [0.46, 0.5]])
    alpha = t.approach_fraction(np.ones(2))
    assert step.solve(p, p[::-1].copy(), alpha) is None
    parting = step.solve(p, p + np.array([[-0.01, 0.0], [0.01, 0.0]]), alpha)
    assert parting is not None
    assert parting[0, 0] < 0.0 < parting[1, 0]


@pytest.mark.parametrize(
    "changed", ["configuration_gain", "collision_gain", "detection_distance", "min_distance"]
)
def test_closed_form_is_refused_when_mink_limits_differ_from_its_tuning(changed: str) -> None:
    scenario = mink_scenario([[0.3, 0.3], [0.6, 0.6], [0.3, 0.7]])
    world = mink_world(scenario)
    layer = mink_filter(scenario, world)
    model = layer.configuration.model
    configuration_limit, velocity_limit, collision = layer.limits
    assert isinstance(configuration_limit, mink.ConfigurationLimit)
    assert isinstance(velocity_limit, mink.VelocityLimit)
    assert isinstance(collision, safety.row_limit.HullPairsLimit)

    def build(tuning: Tuning) -> SeparableStep | None:
        return SeparableStep.build(
            model,
            layer.configuration.data,
            qpos_adr=world.qpos_adr,
            dof_adr=world.dof_adr,
            site_ids=[model.site(f"{robot_prefix(i)}center").id for i in range(3)],
            hull_geoms=world.hull_geom_ids,
            tasks=layer.tasks,
            limits=(configuration_limit, velocity_limit, collision),
            tuning=tuning,
        )

    assert build(layer.tuning) is not None
    other = dataclasses.replace(layer.tuning, **{changed: 1.5 * getattr(layer.tuning, changed)})
    assert build(other) is None


# --------------------------------------------------------------------------------------------
# solve()'s fused arithmetic is steps() and binding() bit for bit.


def separate_solve(
    step: SeparableStep, p: np.ndarray, targets: np.ndarray, alpha: np.ndarray
) -> np.ndarray | None:
    """solve() as steps() then binding() over every pair: the definition it must equal."""
    dq, trusted = step.steps(p, targets, alpha)
    if not trusted.all():
        return None
    if step.binding(p, dq, step.first, step.second).any():
        return None
    return dq / step.dt


def twelve_robots(tuning: Tuning) -> SeparableStep:
    n = 12
    pairs = np.array([(a, b) for a in range(n) for b in range(a + 1, n)])
    return SeparableStep(
        site_offset=np.zeros((n, 2)),
        weight=np.ones((n, 2)),
        lower=np.full((n, 2), ROBOT_RADIUS),
        upper=np.full((n, 2), 1.0 - ROBOT_RADIUS),
        step_limit=np.full((n, 2), tuning.max_speed * tuning.dt),
        pairs=pairs,
        radius_sum=np.full(len(pairs), HULL_DIAMETER),
        tuning=tuning,
    )


@pytest.mark.parametrize("case", ["spread", "packed", "walls", "non-finite", "overflow"])
def test_solve_is_steps_then_binding_bit_for_bit(case: str) -> None:
    t = SHIPPED_TUNING
    step = twelve_robots(t)
    rng = np.random.default_rng(7)
    outcomes = set()
    for _ in range(300):
        packed = case == "packed"
        p = random_layout(rng, 12, 0.25 if packed else 0.96, 0.0 if packed else 0.05)
        targets = p + rng.normal(0.0, 0.02 if case != "walls" else 0.5, p.shape)
        if case == "walls":  # some robots just beyond their range: an empty box, untrusted
            p[rng.integers(0, 12), rng.integers(0, 2)] = rng.uniform(0.0, 0.0205)
        if case == "non-finite":
            targets[rng.integers(0, 12), rng.integers(0, 2)] = rng.choice([np.nan, np.inf])
        gains = rng.choice([1.0, 0.3], 12)
        if case == "overflow":  # finite steps whose sum overflows: the sum test must not decide
            targets[:] = 1.7e308
            gains[:] = 1e6  # alpha near 1
        alpha = t.approach_fraction(gains)
        with np.errstate(over="ignore"):  # the overflowing sum, as in a run (see Simulation)
            if case == "overflow":
                assert np.isinf((step.task_scale * alpha[:, None] * (targets - p)).sum())
            expected = separate_solve(step, p, targets, alpha)
            got_both = (step.solve(p, targets, alpha), step.solve_gains(p, targets, gains))
        for got in got_both:
            assert (got is None) == (expected is None)
            if expected is not None:
                assert got is not None
                assert got.tobytes() == expected.tobytes()
        outcomes.add(expected is None)
    if case in ("spread", "overflow"):
        assert False in outcomes
    elif case == "non-finite":
        assert outcomes == {True}
    else:
        assert outcomes == {False, True}  # both kinds of tick were compared


def test_solve_gains_follows_the_gains_values_not_the_array() -> None:
    t = SHIPPED_TUNING
    step = two_robots(t)
    p = np.array([[0.2, 0.2], [0.8, 0.8]])
    targets = p + 0.001
    gains = np.ones(2)
    first = step.solve_gains(p, targets, gains)
    gains[1] = 0.3  # the same array, new values: alpha is computed again
    second = step.solve_gains(p, targets, gains)
    assert first is not None and second is not None
    expected = step.solve(p, targets, t.approach_fraction(np.array([1.0, 0.3])))
    assert expected is not None
    assert second.tobytes() == expected.tobytes() != first.tobytes()


def test_fast_range_test_follows_replaced_radius_sums() -> None:
    t = SHIPPED_TUNING
    step = two_robots(t)
    p = np.array([[0.3, 0.5], [0.5, 0.5]])  # 0.2 apart: out of range of hulls 0.04 across
    targets = p[::-1].copy()  # heading into each other
    alpha = t.approach_fraction(np.ones(2))
    assert step.solve(p, targets, alpha) is not None
    step.radius_sum = np.array([0.18])  # as MinkSafety replaces it: now the pair is in range
    assert step.solve(p, targets, alpha) is None


def test_solve_at_the_edges_of_the_band_where_range_ends_cannot_bind() -> None:
    # Robots on either side of the band's bounds (a few ulps and a few steps), pushed out
    # toward their range ends: inside, the fast box must be steps()'s box, bit for bit.
    t = SHIPPED_TUNING
    step = twelve_robots(t)
    gain = t.configuration_gain
    inside = [0, 0]
    for bound, outward in ((step._inner_low, -1.0), (step._inner_high, 1.0)):
        for shift in (-3e-3, -1e-11, -1e-13, 0.0, 1e-13, 1e-11, 3e-3):
            p = np.array([(x, y) for y in (0.35, 0.5, 0.65) for x in (0.3, 0.43, 0.56, 0.69)])
            p[0, 0] = p[1, 1] = bound / gain * (1.0 + shift)
            targets = p.copy()
            targets[0, 0] += outward
            targets[1, 1] += outward
            alpha = t.approach_fraction(np.ones(12))
            expected = separate_solve(step, p, targets, alpha)
            got = step.solve(p, targets, alpha)
            assert expected is not None and got is not None
            assert got.tobytes() == expected.tobytes()
            scaled = gain * p
            inside[outward > 0] += bool(
                scaled.min() >= step._inner_low and scaled.max() <= step._inner_high
            )
    assert inside[0] > 0 and inside[1] > 0  # the fast box was taken at both ends


def test_closest_is_min_pair_distance_only_while_the_pairs_are_every_pair() -> None:
    from masnet_mj.metrics import min_pair_distance

    t = SHIPPED_TUNING
    step = twelve_robots(t)
    rng = np.random.default_rng(11)
    alpha = t.approach_fraction(np.ones(12))
    for _ in range(200):
        p = random_layout(rng, 12, 0.4, 0.0)
        step.solve(p, p + rng.normal(0.0, 0.01, p.shape), alpha)
        assert step.closest is not None and step.closest[0] is p
        assert step.closest[1] == min_pair_distance(p)  # the same float, bit for bit
    kept = step.first != 0  # robot 0 removed, as MinkSafety drops its pairs
    step.first, step.second = step.first[kept], step.second[kept]
    step.radius_sum = step.radius_sum[kept]
    p = random_layout(rng, 12, 0.4, 0.0)
    step.solve(p, p, alpha)
    assert step.closest is None
