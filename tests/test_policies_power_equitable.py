import numpy as np
import pytest

from masnet_mj import Simulation, load_scenario
from masnet_mj.field import sensor_readings
from masnet_mj.layout import sensor_positions
from masnet_mj.metrics import information_uncertainty, workload_imbalance
from masnet_mj.partition import partition
from masnet_mj.partition.equitable import equalize_weights
from masnet_mj.partition.power import power_assignment
from masnet_mj.placement import grid_sensors
from masnet_mj.policies import PowerEquitablePolicy, policy_class
from masnet_mj.scenario import Scenario, SensorConfig
from masnet_mj.voronoi import VoronoiDiagram


def power_partition(sensors, readings, robots, weights, area):
    """The power cells' partition (assignment, workloads, centroids) and each sensor's cost."""
    assignment, cost = power_assignment(sensors, robots, weights)
    return partition(sensors, readings, robots, area, assignment=assignment), cost


SOURCES = np.array([[0.3, 0.3], [0.3, 0.7], [0.7, 0.3], [0.7, 0.7]])


def _paper_field(grid=100):
    sensors = grid_sensors(grid, grid)
    readings = sensor_readings(sensors, SOURCES, np.full(4, 0.6), np.full(4, 10.0), 0.1)
    return sensors, readings, 1.0 / len(sensors)


def test_registered_as_power_equitable():
    assert policy_class("power-equitable") is PowerEquitablePolicy


def test_dual_ascent_raises_the_weight_of_a_light_cell():
    sensors, readings, area = _paper_field()
    robots = np.random.default_rng(0).uniform(0.1, 0.9, (8, 2))
    start, _ = power_partition(sensors, readings, robots, np.zeros(8), area)
    lightest = int(np.argmin(start.masses))
    heaviest = int(np.argmax(start.masses))
    balance = equalize_weights(sensors, readings, robots, area, np.zeros(8), 1.0, 3, 1e-6)
    assert balance.weights[lightest] > 0 > balance.weights[heaviest]
    assert balance.partition.masses[lightest] > start.masses[lightest]


def test_fixed_robots_reach_equal_workloads():
    sensors, readings, area = _paper_field()
    robots = np.random.default_rng(1).uniform(0.1, 0.9, (12, 2))
    balance = equalize_weights(sensors, readings, robots, area, np.zeros(12), 1.0, 400, 1e-3)
    masses = balance.partition.masses
    assert np.max(np.abs(masses - masses.mean())) <= 1e-2 * masses.mean()


def test_empty_cell_gains_sensors():
    sensors, readings, area = _paper_field(40)
    robots = np.array([[0.3, 0.3], [0.7, 0.7], [0.31, 0.31]])
    weights = np.array([0.0, 0.0, -1.0])  # robot 2's power cell is empty
    empty, _ = power_partition(sensors, readings, robots, weights, area)
    assert empty.masses[2] == 0.0
    np.testing.assert_array_equal(empty.centroids[2], robots[2])  # it holds still
    balance = equalize_weights(sensors, readings, robots, area, weights, 1.0, 200, 1e-3)
    assert balance.partition.masses[2] > 0.5 * balance.partition.masses.mean()


def test_zero_total_mass_keeps_the_weights():
    sensors, _, area = _paper_field(20)
    robots = np.array([[0.2, 0.2], [0.8, 0.8]])
    weights = np.array([0.01, -0.01])
    balance = equalize_weights(sensors, np.zeros(len(sensors)), robots, area, weights, 1.0)
    np.testing.assert_array_equal(balance.weights, weights)
    assert balance.evaluations == 1
    np.testing.assert_array_equal(balance.partition.centroids, robots)


def test_policy_places_sensors_as_the_simulation_does():
    scenario = Scenario(
        sensors=SensorConfig(layout="random", count=300, layout_seed=4),
        policy=Scenario().policy.__class__(algorithm="power-equitable"),
    )
    policy = PowerEquitablePolicy(scenario)
    np.testing.assert_array_equal(policy.sensors, sensor_positions(scenario))


@pytest.fixture(scope="module")
def paper_run():
    scenario = load_scenario(
        "scenarios/paper-static-cvt.toml",
        ["policy.algorithm=power-equitable", "safety.mode=none"],
        duration=6.0,
    )
    simulation = Simulation(scenario)
    return simulation, simulation.run()


def test_paper_field_run_ends_with_workloads_within_one_percent(paper_run):
    simulation, result = paper_run
    masses = simulation.policy.power_cells.masses
    assert np.max(np.abs(masses - masses.mean())) <= 1e-2 * masses.mean()
    # The loop measures the workloads on the power cells the robots serve.
    np.testing.assert_array_equal(result.workloads[-1], masses)


def test_loop_measures_h1_and_h2_on_the_served_power_cells(paper_run):
    simulation, result = paper_run
    cells = simulation.policy.power_cells
    positions = result.positions_final
    readings = simulation.field_model.read(result.sources_final, np.random.default_rng(0))
    h1 = information_uncertainty(
        simulation.sensors, readings, positions, cells.assignment, simulation.cell_area
    )
    assert result.h1[-1] == pytest.approx(h1, rel=1e-9)
    assert result.h2[-1] == pytest.approx(workload_imbalance(cells.masses), rel=1e-9)
    # ... which are not the nearest-robot cells of the same positions: those are unbalanced.
    nearest = partition(simulation.sensors, readings, positions, simulation.cell_area)
    assert workload_imbalance(nearest.masses) > 100 * result.h2[-1]


def test_two_runs_of_one_simulation_agree(paper_run):
    simulation, result = paper_run
    again = simulation.run()
    np.testing.assert_array_equal(again.positions_final, result.positions_final)


def test_the_cells_a_run_draws_are_the_power_cells_its_robots_serve():
    scenario = load_scenario(
        "scenarios/paper-static-cvt.toml",
        ["policy.algorithm=power-equitable", "safety.mode=none"],
        duration=2.0,
    )
    seen = []
    Simulation(scenario).run(observers=[lambda state: seen.append(state) if state.final else None])
    state = seen[-1]
    cells = state.cells
    assert cells is not None and len(cells) == 12
    sensors = Simulation(scenario).sensors
    for i, cell in enumerate(cells):
        mine = sensors[state.partition.assignment == i]
        edge = np.roll(cell, -1, axis=0) - cell
        rel = mine[:, None, :] - cell[None, :, :]
        cross = edge[None, :, 0] * rel[:, :, 1] - edge[None, :, 1] * rel[:, :, 0]
        assert np.all(cross >= -1e-9)  # every served sensor inside its robot's polygon
    # ... and they are not the Voronoi cells of the same positions
    plain = VoronoiDiagram(state.positions, 1.0).cells
    assert any(len(a) != len(b) or not np.allclose(a, b) for a, b in zip(cells, plain, strict=True))


def _fixed_robots_observations(ticks):
    from masnet_mj.policies import Observation

    robots = np.random.default_rng(9).uniform(0.1, 0.9, (12, 2))
    part = partition(*_paper_field(20)[:2], robots, 1.0 / 400)
    return [Observation(robots, np.zeros_like(robots), part, SOURCES)] * ticks


def _paper_policy():
    scenario = Scenario(
        sensors=SensorConfig(grid=(20, 20)),
        policy=Scenario().policy.__class__(algorithm="power-equitable"),
    )
    return PowerEquitablePolicy(scenario)


def test_reset_starts_the_ascent_again_from_zero_weights():
    policy = _paper_policy()

    def run():
        rng = np.random.default_rng(0)
        decisions = [policy.decide(o, rng) for o in _fixed_robots_observations(3)]
        return [d.targets.positions for d in decisions], policy.weights.copy()

    first_targets, first_weights = run()
    assert np.any(first_weights != 0.0)
    policy.reset()
    np.testing.assert_array_equal(policy.weights, np.zeros(12))
    again_targets, again_weights = run()
    np.testing.assert_array_equal(again_weights, first_weights)
    for a, b in zip(first_targets, again_targets, strict=True):
        np.testing.assert_array_equal(a, b)


def test_a_new_random_stream_without_reset_warm_starts_from_the_last_weights():
    policy, fresh = _paper_policy(), _paper_policy()
    observation = _fixed_robots_observations(1)[0]
    policy.decide(observation, np.random.default_rng(0))
    policy.decide(observation, np.random.default_rng(1))  # the run goes on
    fresh.decide(observation, np.random.default_rng(1))
    assert np.any(policy.weights != fresh.weights)
