"""The safety layer: mink's references are collision-free, bounded, speed-limited, transparent
when no limit binds, and a failed solve holds the robots and is counted."""

from __future__ import annotations

import textwrap
from pathlib import Path
from typing import Any

import mink
import numpy as np
import pytest
import qpsolvers

from masnet_mj import cli, control, safety
from masnet_mj.exceptions import ScenarioError
from masnet_mj.scenario import ROBOT_RADIUS, Scenario, load_scenario, scenario_from_dict
from masnet_mj.simulation import Simulation, make_reference_filter
from masnet_mj.world import World

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"
SHIPPED = sorted(SCENARIOS.glob("*.toml"))
HULL_DIAMETER = 2 * ROBOT_RADIUS
SEED = 0


def mink_scenario(positions: list[list[float]], **safety_keys: Any) -> Scenario:
    return scenario_from_dict(
        {
            "robots": {"count": len(positions), "positions": positions},
            "safety": {"mode": "mink", **safety_keys},
        }
    )


def mink_filter(scenario: Scenario) -> safety.MinkSafety:
    world = World.build(
        np.array(scenario.robots.positions),
        np.zeros((0, 2)),
        timestep=scenario.control.timestep,
        force_limit=scenario.control.force_limit,
    )
    reference_filter = make_reference_filter(scenario, world)
    assert isinstance(reference_filter, safety.MinkSafety)
    return reference_filter


def run_summary(name: str, *overrides: str, duration: float | None = None) -> dict[str, Any]:
    scenario = load_scenario(SCENARIOS / name, overrides, seed=SEED, duration=duration)
    return Simulation(scenario).run().summary()


# --------------------------------------------------------------------------------------------
# One IK step.


@pytest.mark.parametrize("gain", [1.0, 0.3])
def test_reference_is_transparent_when_no_limit_binds(gain: float) -> None:
    # Robot 0 in open space with a near target; robot 1 far away (its pair is out of range).
    scenario = mink_scenario([[0.5, 0.5], [0.85, 0.85]])
    layer = mink_filter(scenario)
    p = np.array([[0.5, 0.5], [0.85, 0.85]])
    p_dot = np.array([[0.01, -0.02], [0.0, 0.0]])
    targets = np.array([[0.52, 0.49], [0.85, 0.85]])
    gains = np.array([gain, 1.0])
    ref = layer.filter(p, p_dot, targets, gains)
    assert not ref.failed
    kp, kd = scenario.control.kp * gains, scenario.control.kd
    through_mink = control.pd_acceleration(p, p_dot, ref.positions, ref.velocities, kp, kd)
    eq8 = control.pd_acceleration(p, p_dot, targets, 0.0, kp, kd)
    np.testing.assert_allclose(through_mink, eq8, rtol=1e-6, atol=1e-9)
    np.testing.assert_allclose(ref.positions, p + ref.velocities * layer.dt, atol=1e-12)


def test_reference_speed_is_capped_at_max_speed_per_axis() -> None:
    layer = mink_filter(mink_scenario([[0.5, 0.5], [0.1, 0.9]], max_speed=0.05))
    p = np.array([[0.5, 0.5], [0.1, 0.9]])
    ref = layer.filter(p, np.zeros_like(p), np.array([[0.9, 0.2], [0.1, 0.9]]), np.ones(2))
    speed = np.abs(ref.velocities[0])
    assert np.all(speed <= 0.05 + 1e-9)
    assert speed.max() == pytest.approx(0.05, rel=1e-6)  # the limit binds toward a far target
    assert ref.velocities[0, 0] > 0 and ref.velocities[0, 1] < 0


def test_reference_stays_inside_the_arena_near_a_wall() -> None:
    layer = mink_filter(mink_scenario([[0.97, 0.5], [0.5, 0.5]]))
    p = np.array([[0.97, 0.5], [0.5, 0.5]])
    upper = 1.0 - ROBOT_RADIUS  # the slide joint's range: the arena shrunk by the hull radius
    ref = layer.filter(p, np.zeros_like(p), np.array([[1.5, 0.5], [0.5, 0.5]]), np.ones(2))
    assert p[0, 0] < ref.positions[0, 0] <= upper
    assert ref.velocities[0, 0] == pytest.approx(layer.approach_rate * (upper - 0.97), rel=1e-6)


def test_closing_speed_of_a_pair_is_bounded_by_its_gap() -> None:
    min_distance = 0.005
    p = np.array([[0.40, 0.5], [0.46, 0.5]])
    layer = mink_filter(mink_scenario(p.tolist(), min_distance=min_distance))
    # Each robot heads for the other's centre (an encroach move), far faster than allowed.
    ref = layer.filter(p, np.zeros_like(p), p[::-1].copy(), np.ones(2))
    closing = ref.velocities[0, 0] - ref.velocities[1, 0]
    gap = 0.06 - HULL_DIAMETER
    assert closing == pytest.approx(layer.approach_rate * (gap - min_distance), rel=1e-4)
    assert np.allclose(ref.velocities[:, 1], 0.0, atol=1e-9)


def test_pair_inside_min_distance_may_part_but_not_close() -> None:
    p = np.array([[0.40, 0.5], [0.443, 0.5]])  # gap 0.003 < min_distance 0.005
    layer = mink_filter(mink_scenario(p.tolist(), min_distance=0.005))
    ref = layer.filter(p, np.zeros_like(p), p[::-1].copy(), np.ones(2))
    assert ref.velocities[0, 0] - ref.velocities[1, 0] <= 1e-9
    away = layer.filter(p, np.zeros_like(p), p + np.array([[-0.1, 0.0], [0.1, 0.0]]), np.ones(2))
    assert away.velocities[0, 0] < 0 < away.velocities[1, 0]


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
    layer.fast_path = True
    before = layer.fast_solves
    fast = layer.filter(p, np.zeros_like(p), targets, gains)
    taken = layer.fast_solves == before + 1
    layer.fast_path = False
    qp = layer.filter(p, np.zeros_like(p), targets, gains)
    layer.fast_path = True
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
    raise AssertionError(case)


@pytest.mark.parametrize(
    "case", ["far-apart", "near-walls", "speed-cap", "packed", "packed-gentle"]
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
    check.fast_path = False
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
# Failures.


@pytest.mark.parametrize(
    "error",
    [mink.NoSolutionFound("daqp"), qpsolvers.SolverError("daqp crashed"), ValueError("NaN in H")],
    ids=["no-solution", "solver-error", "value-error"],
)
def test_failed_solve_holds_position(monkeypatch: pytest.MonkeyPatch, error: Exception) -> None:
    def fail(*args: Any, **kwargs: Any) -> np.ndarray:
        raise error

    layer = mink_filter(mink_scenario([[0.3, 0.3], [0.6, 0.6]]))
    layer.fast_path = False  # the closed form never fails; this is the QP's failure handling
    monkeypatch.setattr(mink, "solve_ik", fail)
    p = np.array([[0.3, 0.3], [0.6, 0.6]])
    ref = layer.filter(p, np.ones_like(p), np.array([[0.9, 0.9], [0.1, 0.1]]), np.ones(2))
    assert ref.failed
    np.testing.assert_array_equal(ref.positions, p)
    np.testing.assert_array_equal(ref.velocities, np.zeros_like(p))
    assert ref.solve_ms >= 0.0


def test_non_finite_solution_holds_position(monkeypatch: pytest.MonkeyPatch) -> None:
    layer = mink_filter(mink_scenario([[0.3, 0.3], [0.6, 0.6]]))
    layer.fast_path = False
    nv = layer.configuration.model.nv
    monkeypatch.setattr(mink, "solve_ik", lambda *a, **k: np.full(nv, np.nan))
    p = np.array([[0.3, 0.3], [0.6, 0.6]])
    ref = layer.filter(p, np.zeros_like(p), np.array([[0.9, 0.9], [0.1, 0.1]]), np.ones(2))
    assert ref.failed
    np.testing.assert_array_equal(ref.positions, p)


def test_failed_solves_are_counted_and_robots_stay_put(monkeypatch: pytest.MonkeyPatch) -> None:
    def fail(*args: Any, **kwargs: Any) -> np.ndarray:
        raise mink.NoSolutionFound("daqp")

    monkeypatch.setattr(mink, "solve_ik", fail)
    scenario = load_scenario(SCENARIOS / "paper-static-cvt.toml", duration=0.2)
    sim = Simulation(scenario)
    assert isinstance(sim.safety, safety.MinkSafety)
    sim.safety.fast_path = False
    result = sim.run()
    summary = result.summary()
    assert summary["safety_failures"] == scenario.n_ticks
    # Robots start at rest; a held reference at rest commands no force, so nobody moves.
    np.testing.assert_allclose(result.positions_final, sim.start, atol=1e-12)


# --------------------------------------------------------------------------------------------
# Scenario keys.


def write_scenario(tmp_path: Path, safety_table: str, extra: str = "") -> Path:
    path = tmp_path / "bad.toml"
    path.write_text(textwrap.dedent(f"[safety]\n{safety_table}\n{extra}"), encoding="utf-8")
    return path


def test_safety_defaults() -> None:
    config = scenario_from_dict({}).safety
    assert (config.mode, config.max_speed, config.min_distance) == ("none", 0.1, 0.005)


@pytest.mark.parametrize(
    ("table", "extra", "message"),
    [
        ('mode = "mpc"', "", "safety.mode: unknown value 'mpc'. Available: none, mink"),
        ("max_speed = 0", "", "safety.max_speed: must be positive, got 0.0"),
        ("max_speed = nan", "", "safety.max_speed: must be finite, got nan"),
        ('max_speed = "fast"', "", "safety.max_speed: must be a number, got a string"),
        ("min_distance = -0.01", "", "safety.min_distance: must be non-negative, got -0.01"),
        (
            "speed = 0.1",
            "",
            "safety.speed: unknown key. Available keys: mode, max_speed, min_distance",
        ),
        (
            'mode = "mink"',
            "[control]\nkd = 0.0",
            "control.kd: must be positive with safety.mode = 'mink'",
        ),
    ],
)
def test_bad_safety_key_names_file_key_and_reason(
    tmp_path: Path, table: str, extra: str, message: str
) -> None:
    path = write_scenario(tmp_path, table, extra)
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    assert str(info.value) == f"{path}: {message}"


def test_bad_safety_override_exits_2_with_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "out"
    status = cli.main(
        [
            "run",
            str(SCENARIOS / "paper-static-cvt.toml"),
            "--out",
            str(out),
            "--set",
            "safety.min_distance=-1",
        ]
    )
    assert status == 2
    assert capsys.readouterr().err == (
        "masnet-mj: --set: safety.min_distance: must be non-negative, got -1.0\n"
    )
    assert not out.exists()


# --------------------------------------------------------------------------------------------
# Whole runs.


@pytest.fixture(scope="module")
def consensus_mink() -> dict[str, Any]:
    return run_summary("paper-static-consensus.toml", "safety.mode=mink")


@pytest.fixture(scope="module")
def cvt_mink() -> dict[str, Any]:
    return run_summary("paper-static-cvt.toml", "safety.mode=mink")


@pytest.mark.parametrize("path", SHIPPED, ids=[p.stem for p in SHIPPED])
def test_shipped_scenarios_use_mink(path: Path) -> None:
    assert load_scenario(path).safety.mode == "mink"


def test_robots_touch_without_safety() -> None:
    # The packed start sends every robot off at once: they collide within the first seconds.
    summary = run_summary("paper-static-consensus.toml", "safety.mode=none", duration=10.0)
    assert summary["robot_contacts"] > 0 or summary["min_pair_distance"] < HULL_DIAMETER


def test_mink_keeps_robots_apart_over_the_whole_run(consensus_mink: dict[str, Any]) -> None:
    min_distance = load_scenario(SCENARIOS / "paper-static-consensus.toml").safety.min_distance
    assert consensus_mink["safety"] == "mink"
    assert consensus_mink["robot_contacts"] == 0
    assert consensus_mink["min_pair_distance"] >= HULL_DIAMETER + min_distance - 5e-4


def test_cvt_converges_with_mink(cvt_mink: dict[str, Any]) -> None:
    assert cvt_mink["robot_contacts"] == 0
    assert cvt_mink["mean_centroid_distance_final"] < 0.005


def test_consensus_h2_at_most_a_quarter_of_cvt_with_mink(
    consensus_mink: dict[str, Any], cvt_mink: dict[str, Any]
) -> None:
    assert consensus_mink["seed"] == cvt_mink["seed"] == SEED
    assert consensus_mink["h2_tail_mean"] <= 0.25 * cvt_mink["h2_tail_mean"]
