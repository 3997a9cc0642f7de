"""Faults: failed robots' sensors go to working robots, the rest re-balance and re-cover."""

import numpy as np
import pytest

from masnet_mj.exceptions import ScenarioError
from masnet_mj.faults import FaultSchedule, partition_working
from masnet_mj.partition import PartitionTracker
from masnet_mj.scenario import load_scenario
from masnet_mj.scenario.fault_config import FaultConfig
from masnet_mj.simulation import Simulation

FAIL_TWO = [
    "faults=[{kind='robot_fails', time=15.0, robot=3}, {kind='robot_fails', time=15.0, robot=7}]"
]


def _run(algorithm, overrides, duration=30.0):
    s = load_scenario(
        "scenarios/paper-static-consensus.toml",
        [f"policy.algorithm={algorithm}", "safety.mode=none", *overrides],
        duration=duration,
    )
    states = []
    result = Simulation(s).run(observers=[states.append])
    return result.summary(), states


def test_a_failed_robots_sensors_all_go_to_working_robots():
    rng = np.random.default_rng(0)
    sensors, robots = rng.uniform(0, 1, (500, 2)), rng.uniform(0, 1, (6, 2))
    working = np.array([True, False, True, True, False, True])
    tracker = PartitionTracker(sensors, 1.0 / 500)
    part = partition_working(tracker, robots, working, np.ones(500))
    assert set(np.unique(part.assignment)) <= {0, 2, 3, 5}
    assert part.masses[~working].tolist() == [0.0, 0.0]
    nearest = np.flatnonzero(working)[
        np.argmin(np.linalg.norm(sensors[:, None] - robots[working][None], axis=2), axis=1)
    ]
    assert np.array_equal(part.assignment, nearest)


def test_sensor_dropout_drops_the_fraction_from_its_own_stream():
    fault = FaultConfig(kind="sensors_drop", time=1.0, fraction=0.3)
    schedule = FaultSchedule((fault,), 4, 1000, np.random.default_rng(1), rate=50.0)
    assert schedule.apply(49) == []
    assert schedule.apply(50) == [fault]
    assert int(schedule.reporting.sum()) == 700


def test_a_robot_fault_needs_a_robot():
    with pytest.raises(ScenarioError) as info:
        FaultConfig(kind="robot_fails", time=1.0)
    assert str(info.value) == "FaultConfig: faults.robot: is required with kind = 'robot_fails'"


def test_consensus_rebalances_the_remaining_ten():
    summary, states = _run("consensus", FAIL_TWO)
    last = states[-1]
    assert not np.isin(last.partition.assignment, [3, 7]).any()
    event = summary["fault_events"][0]
    assert event["time"] == 15.0
    # Judged by the ten's workload spread (CV^2), back within 2x of the twelve's before.
    assert event["measure"] == "workload_cv2"
    assert event["recovery_time"] is not None, event["recovery_reason"]
    assert event["final_ratio"] <= event["recovery_factor"]


def test_cvt_recovers_the_hole():
    summary, states = _run("cvt", FAIL_TWO)
    event = summary["fault_events"][0]
    # The hole raises H1; the ten left spread out and lower it again.
    assert event["h1_after"] > states[749].h1
    assert states[-1].h1 < 0.9 * event["h1_after"]
    assert states[-1].mean_centroid_distance < 0.01


def test_thirty_percent_sensor_dropout_still_converges():
    _, states = _run("cvt", ["faults=[{kind='sensors_drop', time=0.0, fraction=0.3}]"], 20.0)
    assert states[-1].mean_centroid_distance < 0.01


def test_a_removed_robot_collides_again_in_the_next_run():
    s = load_scenario(
        "scenarios/paper-static-cvt.toml",
        ["safety.mode=none", "faults=[{kind='robot_fails', time=0.5, robot=2, remove=true}]"],
        duration=1.0,
    )
    simulation = Simulation(s)
    first = simulation.run()
    hull = simulation.world.hull_geom_ids[2]
    assert simulation.world.model.geom_contype[hull] == 0  # removed during the run
    second = simulation.run()
    np.testing.assert_array_equal(second.positions_final, first.positions_final)
    # Before the fault of the second run the hull collides as compiled.
    simulation.world.reset(first.positions_final, first.sources_final)
    assert simulation.world.model.geom_contype[hull] != 0


def test_pairs_with_a_removed_robot_leave_the_smallest_robot_distance():
    # Robots drive over robot 0's hull once it is removed (it collides with nothing): 3.7 mm
    # from it in this run, which min_pair_distance reported before; only the scene's pairs count.
    s = load_scenario(
        "scenarios/paper-static-consensus.toml",
        ["faults=[{kind='robot_fails', time=2.0, robot=0, remove=true}]"],
    )
    states = []
    summary = Simulation(s).run(observers=[states.append]).summary()
    after = [st for st in states if st.time >= 2.0]
    every = [float(np.min(_distances(st.positions))) for st in after]
    assert min(every) < 0.01  # robot 0 is driven over
    assert summary["min_pair_distance"] > 0.044 and summary["robot_contacts"] == 0
    for st in after[::50]:
        assert st.min_pair_distance == pytest.approx(np.min(_distances(st.positions[1:])))


def _distances(positions):
    d = np.linalg.norm(positions[:, None] - positions[None], axis=2)
    return d[np.triu_indices(len(positions), 1)]


@pytest.mark.parametrize("probability", [1.0, 0.5])
def test_failed_links_carry_no_workload(probability):
    def encroaching(faults):
        s = load_scenario(
            "scenarios/paper-static-consensus.toml", [f"faults={faults}"], duration=4.0
        )
        states = []
        Simulation(s).run(observers=[states.append])
        return sum(st.encroaching for st in states)

    intact = encroaching("[]")
    failing = encroaching(f"[{{kind='links_fail', time=0.0, probability={probability}}}]")
    assert intact > 1000
    if probability == 1.0:
        assert failing == 0  # no neighbour to encroach on: every robot runs CVT
    else:
        assert 0.5 * intact < failing < 0.9 * intact


@pytest.mark.parametrize(
    "faults",
    [
        # nobody has joined yet
        "[{kind='robot_joins', time=0.3, robot=0}, {kind='robot_joins', time=0.3, robot=1}]",
        # everybody fails, one of them removed
        "[{kind='robot_fails', time=0.1, robot=0}, "
        "{kind='robot_fails', time=0.1, robot=1, remove=true}]",
    ],
)
def test_a_team_with_nobody_working_runs_on(scenario_dir, faults):
    scenario = load_scenario(
        scenario_dir / "paper-static-cvt.toml",
        ["robots.count=2", f"faults={faults}"],
        duration=0.6,
    )
    states = []
    result = Simulation(scenario).run(observers=[states.append])
    assert result.status == "complete" and len(result.times) == 31
    idle = [s for s in states if 0.1 < s.time < 0.3 or ("joins" in faults and s.time < 0.3)]
    assert idle
    for state in idle:
        # nobody works: no workload, every target the robot itself, H1 still measured
        assert np.all(state.partition.masses == 0.0) and np.isfinite(state.h1) and state.h1 > 0
        np.testing.assert_array_equal(state.partition.centroids, state.positions)
        assert state.h2 == 0.0
    if "joins" in faults:  # once they join, they work again
        assert np.all(states[-1].partition.masses > 0)


def test_a_fault_happens_at_the_tick_of_its_time_by_the_rounding_rule():
    # 0.07 s at 50 Hz is tick 3.5000000000000004 -> 4; 0.05 s is 2.5 -> 3 (halves go later);
    # 0.029 s (1.45) -> 1: the tick nearest the time, never a summed clock's.
    faults = [FaultConfig(kind="sensors_drop", time=t, fraction=0.1) for t in (0.07, 0.05, 0.029)]
    schedule = FaultSchedule(tuple(faults), 4, 1000, np.random.default_rng(1), rate=50.0)
    due = {tick: schedule.apply(tick) for tick in range(6)}
    assert due == {0: [], 1: [faults[2]], 2: [], 3: [faults[1]], 4: [faults[0]], 5: []}
