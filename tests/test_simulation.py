"""Converged configurations of the paper scenarios (run once per session, see conftest)."""

import numpy as np

from masnet_mj.field import sensor_readings
from masnet_mj.partition import partition


def test_static_cvt_converges_to_centroids(paper_runs):
    _, result = paper_runs["paper-static-cvt"]
    assert result.summary()["mean_centroid_distance_final"] < 0.005
    # and it got there from far away: the start is nowhere near a CVT
    assert result.mean_centroid_distance[0] > 0.05


def test_cvt_lowers_information_uncertainty(paper_runs):
    _, result = paper_runs["paper-static-cvt"]
    assert result.h1[-1] < 0.1 * result.h1[0]


def test_consensus_h2_at_most_quarter_of_cvt(paper_runs):
    cvt = paper_runs["paper-static-cvt"][1].summary()
    consensus = paper_runs["paper-static-consensus"][1].summary()
    assert consensus["seed"] == cvt["seed"]
    assert consensus["h2_tail_mean"] <= 0.25 * cvt["h2_tail_mean"]


def test_consensus_h2_falls(paper_runs):
    _, result = paper_runs["paper-static-consensus"]
    tail = result.h2[-len(result.h2) // 10 :]
    assert tail.mean() < 0.01 * result.h2[0]


def test_same_start_for_both_algorithms(paper_runs):
    cvt_sim, _ = paper_runs["paper-static-cvt"]
    consensus_sim, _ = paper_runs["paper-static-consensus"]
    np.testing.assert_array_equal(cvt_sim.start, consensus_sim.start)
    assert np.all((cvt_sim.start > 0.0) & (cvt_sim.start < 0.2))


def test_workloads_sum_to_total_sensed_mass(paper_runs):
    sim, result = paper_runs["paper-static-cvt"]
    s = sim.scenario
    readings = sensor_readings(
        sim.sensors, np.array(s.sources.positions), sim.amplitudes, sim.decays, s.field.threshold
    )
    total = readings.sum() * sim.cell_area
    np.testing.assert_allclose(result.workloads.sum(axis=1), total, rtol=1e-12)
    # about the four plumes' integral, 4 * A * pi / k, less what the threshold and walls cut
    assert 0.5 < total < 4 * 0.6 * np.pi / 10


def test_final_centroids_lie_in_their_cells(paper_runs):
    sim, result = paper_runs["paper-static-cvt"]
    s = sim.scenario
    readings = sensor_readings(
        sim.sensors, np.array(s.sources.positions), sim.amplitudes, sim.decays, s.field.threshold
    )
    part = partition(sim.sensors, readings, result.positions_final, sim.cell_area)
    for i in range(sim.n):
        members = sim.sensors[part.assignment == i]
        lo, hi = members.min(axis=0), members.max(axis=0)
        assert np.all(part.centroids[i] >= lo) and np.all(part.centroids[i] <= hi)


def test_robots_stay_in_arena(paper_runs):
    for _, result in paper_runs.values():
        assert np.all((result.positions_final > 0.0) & (result.positions_final < 1.0))
        assert result.warnings == []


def test_ctrl_c_stops_at_the_end_of_a_tick(scenario_dir):
    import os
    import signal

    from masnet_mj.scenario import load_scenario
    from masnet_mj.simulation import Simulation

    seen = []

    def interrupt_at_tick_10(state):
        seen.append(state)
        if state.tick == 10:
            os.kill(os.getpid(), signal.SIGINT)  # delivered inside the observer, mid-tick

    sim = Simulation(load_scenario(scenario_dir / "paper-static-consensus.toml", duration=2.0))
    result = sim.run(observers=[interrupt_at_tick_10])
    assert result.interrupted
    assert len(result.times) == 11 and result.times[-1] == 10 / 50
    # the last row, the last observed state and the final positions are one state
    np.testing.assert_array_equal(result.positions_final, seen[-1].positions)
    assert result.h2[-1] == seen[-1].h2
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler  # handler restored


def test_two_runs_of_one_simulation_are_identical(scenario_dir):
    from masnet_mj.scenario import load_scenario
    from masnet_mj.simulation import Simulation

    sim = Simulation(load_scenario(scenario_dir / "paper-dynamic-consensus.toml", duration=1.0))
    first, second = sim.run(), sim.run()
    assert second.times[0] == 0.0 and second.times[-1] == first.times[-1] == 1.0
    np.testing.assert_array_equal(first.h2, second.h2)
    np.testing.assert_array_equal(first.positions_final, second.positions_final)
    np.testing.assert_array_equal(first.sources_final, second.sources_final)
    assert first.extra["robot_contacts"] == second.extra["robot_contacts"]


def test_every_state_is_observed_once_and_only_the_last_is_final(scenario_dir):
    from masnet_mj.scenario import load_scenario
    from masnet_mj.simulation import Simulation

    scenario = load_scenario(scenario_dir / "paper-static-cvt.toml", duration=0.5)
    seen = []
    Simulation(scenario).run(observers=[seen.append])
    assert [s.tick for s in seen] == list(range(scenario.n_ticks + 1))
    assert [s.final for s in seen] == [False] * scenario.n_ticks + [True]
    # the density is handed over once for static sources, and the cells on demand
    assert seen[0].field is not None and all(s.field is None for s in seen[1:])
    assert len(seen[-1].cells) == scenario.robots.count


def test_min_pair_distance_reused_from_the_safety_layer_is_the_metric(scenario_dir):
    from masnet_mj import metrics
    from masnet_mj.scenario import load_scenario
    from masnet_mj.simulation import Simulation

    scenario = load_scenario(scenario_dir / "paper-static-cvt.toml", duration=6.0)
    sim = Simulation(scenario)
    reused = []

    def check(state) -> None:
        reused.append(state.reference.closest is not None)
        assert state.min_pair_distance == metrics.min_pair_distance(state.positions)

    sim.run(observers=[check])
    assert sum(reused) > 0.9 * len(reused)  # nearly every tick took it from the layer


def test_the_closest_pair_handed_on_is_never_an_earlier_calls(scenario_dir):
    # The closed form measures the closest pair only when it gets as far as its pair test: a
    # call that gives up before (a step it cannot trust) must not hand on the last call's.
    import numpy as np

    from masnet_mj.scenario import load_scenario
    from masnet_mj.simulation import Simulation

    sim = Simulation(load_scenario(scenario_dir / "paper-static-cvt.toml", duration=0.1))
    state = sim.reset()
    gains = np.ones(len(state.positions))
    measured = sim.safety.filter(state.positions, state.velocities, state.positions, gains)
    assert measured.closest is not None
    moved = state.positions + 0.001
    untrusted = state.partition.centroids.copy()
    untrusted[0] = np.nan
    reference = sim.safety.filter(moved, state.velocities, untrusted, gains)
    assert reference.closest is None
