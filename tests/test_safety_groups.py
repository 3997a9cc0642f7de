"""Groups solved apart give the whole-scene QP's references: on random packed configurations at
12 and 50 robots and at every tick of a real run; a failed group holds only its own robots."""

from __future__ import annotations

from itertools import combinations
from typing import Any

import mujoco
import numpy as np
import pytest
from safety_cases import SCENARIOS, SEED, mink_scenario, mink_world, tuned_layer
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from test_safety_closed_form import random_layout

from masnet_mj import safety
from masnet_mj.safety import MinkSafety, group_qp
from masnet_mj.safety import grouped as grouped_path
from masnet_mj.safety.groups import PairMemory, members_by_group, merge_groups, pairs_within
from masnet_mj.scenario import load_scenario
from masnet_mj.simulation import Simulation

# --------------------------------------------------------------------------------------------
# Pairs and groups.


def test_pairs_within_are_the_brute_force_pairs() -> None:
    points = np.random.default_rng(3).uniform(0.0, 1.0, (200, 2))
    expected = [
        (i, j)
        for i, j in combinations(range(200), 2)
        if np.linalg.norm(points[i] - points[j]) <= 0.1
    ]
    np.testing.assert_array_equal(pairs_within(points, 0.1), np.array(expected).reshape(-1, 2))


def test_merging_joins_groups_transitively() -> None:
    labels = np.array([0, 1, 2, 3, 4, 5])
    merged = merge_groups(labels, np.array([[0, 3], [3, 5], [1, 2]]))
    groups = members_by_group(merged, np.unique(merged))
    assert sorted(g.tolist() for g in groups) == [[0, 3, 5], [1, 2], [4]]


@pytest.mark.parametrize("layout", ["random", "chain", "merged-first"])
def test_merging_numbers_the_groups_as_scipys_connected_components(layout: str) -> None:
    # The components of the graph of old labels, each numbered by its smallest old label: a
    # long chain (many hooking rounds) and labels already merged (unused label values).
    rng = np.random.default_rng(11)
    n = 300
    labels = np.arange(n)
    if layout == "chain":
        order = rng.permutation(n)
        joined = np.column_stack([order[:-1], order[1:]])[rng.random(n - 1) < 0.97]
    else:
        joined = rng.integers(0, n, (240, 2))
    if layout == "merged-first":
        labels = merge_groups(labels, rng.integers(0, n, (150, 2)))
    a, b = labels[joined[:, 0]], labels[joined[:, 1]]
    graph = coo_matrix((np.ones(len(a)), (a, b)), shape=(n, n))
    _, component = connected_components(graph, directed=False)
    merged = merge_groups(labels, joined)
    np.testing.assert_array_equal(merged, component[labels])
    assert len(np.unique(merged)) < len(np.unique(labels)) - 20  # groups did merge


def test_a_remembered_pair_is_forgotten_after_its_ticks() -> None:
    memory = PairMemory(5)
    memory.remember(np.array([[0, 1], [2, 3], [1, 4]]), np.array([1, 3, 0]))
    np.testing.assert_array_equal(memory.pairs(), [[0, 1], [2, 3]])  # [1, 4]: not at all
    memory.remember(np.zeros((0, 2), dtype=int), np.zeros(0, dtype=int))
    np.testing.assert_array_equal(memory.pairs(), [[2, 3]])
    memory.remember(np.array([[2, 3]]), np.array([1]))  # seen again: the longer memory stays
    np.testing.assert_array_equal(memory.pairs(), [[2, 3]])
    memory.remember(np.zeros((0, 2), dtype=int), np.zeros(0, dtype=int))
    assert memory.pairs().shape == (0, 2)


# --------------------------------------------------------------------------------------------
# The grouped layer is the whole-scene QP.


def layers(
    positions: np.ndarray, hull_radius: list[float] | None = None
) -> tuple[MinkSafety, MinkSafety]:
    """The grouped layer and the whole-scene QP (no fast path) over robots at ``positions``
    (with models/robot.xml's hulls, or spheres of these radii [m])."""
    world = mink_world(mink_scenario(positions.tolist()))
    if hull_radius is not None:
        world.model.geom_size[world.hull_geom_ids, 0] = hull_radius
        world.model.geom_rbound[world.hull_geom_ids] = hull_radius
    built = [tuned_layer(world, solver=solver) for solver in ("grouped", "qp")]
    assert [layer.solver_for_tick() for layer in built] == ["grouped", "qp"]
    return built[0], built[1]


@pytest.mark.parametrize(
    ("n", "box", "gap"), [(12, 0.2, 0.005), (50, 0.5, 0.005), (40, 0.3, 0.0005)]
)
def test_grouped_references_equal_the_whole_scene_qp(n: int, box: float, gap: float) -> None:
    # gap 0.0005: pairs within the minimum distance (0.005), whose rows ask them to part.
    rng = np.random.default_rng([SEED, n])
    grouped_ticks = 0
    for _ in range(6):
        p = random_layout(rng, n, box, gap)
        grouped, whole = layers(p)
        for crossing in (True, False):
            targets = p[rng.permutation(n)] if crossing else p + rng.normal(0.0, 0.003, p.shape)
            gains = rng.choice([1.0, 0.8, 0.3], n)
            a = grouped.filter(p, np.zeros_like(p), targets, gains)
            b = whole.filter(p, np.zeros_like(p), targets, gains)
            assert a.failed == b.failed == False  # noqa: E712
            np.testing.assert_allclose(a.velocities, b.velocities, rtol=0.0, atol=1e-6)
            np.testing.assert_allclose(a.positions, b.positions, rtol=0.0, atol=1e-6 * whole.dt)
        grouped_ticks += grouped.qp_solves
    assert grouped_ticks > 0  # rows bound: groups were solved by mink, not only the closed form


@pytest.mark.parametrize(
    ("n", "box"), [(12, "[[0.0, 0.0], [0.2, 0.2]]"), (50, "[[0, 0], [0.5, 0.5]]")]
)
def test_every_grouped_reference_of_a_run_is_the_whole_scenes(n: int, box: str) -> None:
    scenario = load_scenario(
        SCENARIOS / "paper-static-consensus.toml",
        [f"robots.count={n}", f"robots.start_box={box}"],
        duration=3.0 if n == 12 else 1.0,
    )
    sim = Simulation(scenario)
    layer = sim.safety
    assert isinstance(layer, MinkSafety)
    layer.solver = "grouped"
    check = MinkSafety.for_world(
        sim.world,
        control_period=layer.dt,
        max_speed=layer.tuning.max_speed,
        min_distance=layer.tuning.min_distance,
        kp=layer.tuning.kp,
        kd=layer.tuning.kd,
        solver="qp",
    )
    differences: list[float] = []

    def compare(state: Any) -> None:
        if state.final:
            return
        whole = check.filter(
            state.positions, state.velocities, state.targets.positions, state.targets.gains
        )
        assert whole.failed == state.reference.failed
        differences.append(float(np.max(np.abs(whole.velocities - state.reference.velocities))))

    result = sim.run(observers=[compare])
    assert len(differences) == scenario.n_ticks
    assert max(differences) <= 1e-6
    assert layer.group_solves > 0
    assert result.extra["robot_contacts"] == 0


# --------------------------------------------------------------------------------------------
# Failures.


def test_a_failed_group_holds_only_its_robots(monkeypatch: pytest.MonkeyPatch) -> None:
    # Robots 0 and 1 head for each other (a binding row: a group); robot 2 is far away.
    p = np.array([[0.40, 0.5], [0.46, 0.5], [0.85, 0.85]])
    grouped, _ = layers(p)

    def fail(H: np.ndarray, *args: Any, **kwargs: Any) -> tuple[np.ndarray, float, int, dict]:
        return np.zeros(len(H)), 0.0, -1, {}  # daqp's "infeasible"

    monkeypatch.setattr(group_qp.daqp, "solve", fail)
    targets = np.array([[0.46, 0.5], [0.40, 0.5], [0.86, 0.84]])
    ref = grouped.filter(p, np.zeros_like(p), targets, np.ones(3))
    assert ref.failed
    np.testing.assert_array_equal(ref.velocities[:2], np.zeros((2, 2)))
    np.testing.assert_array_equal(ref.positions[:2], p[:2])
    assert np.all(ref.velocities[2] != 0.0)  # the far robot takes its closed-form step
    assert grouped.group_solves == 1


def test_other_sphere_hulls_are_grouped_and_give_the_whole_scenes_references() -> None:
    p = np.array([[0.40, 0.5], [0.47, 0.5], [0.52, 0.56], [0.85, 0.85]])
    grouped, whole = layers(p, hull_radius=[0.03, 0.02, 0.025, 0.03])
    targets = p[[2, 0, 1, 3]] + 0.01
    a = grouped.filter(p, np.zeros_like(p), targets, np.ones(4))
    b = whole.filter(p, np.zeros_like(p), targets, np.ones(4))
    assert grouped.group_solves > 0
    np.testing.assert_allclose(a.velocities, b.velocities, rtol=0.0, atol=1e-6)


def test_a_scene_without_the_closed_form_is_not_grouped() -> None:
    world = mink_world(mink_scenario([[0.3, 0.3], [0.6, 0.6]]))
    world.model.geom_type[world.hull_geom_ids] = mujoco.mjtGeom.mjGEOM_BOX  # not spheres
    layer = safety.MinkSafety.for_world(
        world,
        control_period=0.02,
        max_speed=0.1,
        min_distance=0.005,
        kp=8.0,
        kd=5.0,
        solver="grouped",
    )
    assert layer.solver_for_tick() == "qp" and "grouped" not in layer.solvers
    assert layer.scene.built_limits[2] is not None  # the whole-scene QP keeps its rows


def test_a_grouped_layer_builds_the_whole_scene_rows_only_when_ungrouped() -> None:
    # Robots 0 and 1 head for each other: a collision row binds.
    p = np.array([[0.40, 0.5], [0.46, 0.5], [0.85, 0.85]])
    targets = np.array([[0.46, 0.5], [0.40, 0.5], [0.86, 0.84]])
    grouped, whole = layers(p)
    assert grouped.scene.built_limits[2] is None and len(grouped.limits) == 2
    grouped.solver = "closed-form"
    assert grouped.scene.built_limits[2] is not None and len(grouped.limits) == 3
    whole.solver = "closed-form"
    a = grouped.filter(p, np.zeros_like(p), targets, np.ones(3))
    b = whole.filter(p, np.zeros_like(p), targets, np.ones(3))
    assert grouped.qp_solves == 1  # the closed form saw the binding row: the QP ran
    np.testing.assert_array_equal(a.velocities, b.velocities)


def test_a_crowd_remembered_and_grown_first_has_the_same_references_in_fewer_solves(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    # swarm-300's packed start: the crowd presses outwards, its tight rows couple most robots.
    scenario = load_scenario(SCENARIOS / "swarm-300.toml", duration=0.2)
    sim = Simulation(scenario)
    inputs: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []

    def record(state: Any) -> None:
        if not state.final:
            inputs.append((state.positions, state.targets.positions, state.targets.gains))

    sim.run(observers=[record])

    def replay() -> tuple[MinkSafety, list[np.ndarray]]:
        layer = Simulation(scenario).safety
        assert isinstance(layer, MinkSafety) and layer.solver_for_tick() == "grouped"
        return layer, [layer.filter(p, np.zeros_like(p), t, g).velocities for p, t, g in inputs]

    remembering, expected = replay()
    # As before both: tight pairs remembered for one tick, no robot joined before solving.
    monkeypatch.setattr(grouped_path, "SEED_TICKS", 1)
    monkeypatch.setattr(grouped_path, "NEAR_MARGIN", -np.inf)
    forgetting, got = replay()
    assert remembering.largest_group > group_qp.SPARSE_ABOVE
    assert max(float(np.abs(a - b).max()) for a, b in zip(expected, got, strict=True)) <= 1e-9
    assert remembering.group_solves < forgetting.group_solves
