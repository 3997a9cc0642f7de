"""Recovery from a fault: a sustained return into a band around a baseline taken before it."""

from types import SimpleNamespace
from typing import cast

import numpy as np
import pytest

from masnet_mj.faults import FaultSchedule
from masnet_mj.recovery import RecoveryMeter, _trailing_mean, settling, workload_cv2
from masnet_mj.scenario import load_scenario
from masnet_mj.scenario.fault_config import FaultConfig
from masnet_mj.simulation import Simulation
from masnet_mj.tick import TickState


def _state(tick, h2, masses=(1.0, 1.0), assignment=(0, 1), readings=(1.0, 1.0), working=None):
    partition = SimpleNamespace(
        masses=np.asarray(masses, dtype=float), assignment=np.asarray(assignment)
    )
    return cast(
        TickState,
        SimpleNamespace(
            tick=tick,
            time=float(tick),
            h1=0.0,
            h2=h2,
            partition=partition,
            readings=np.asarray(readings, dtype=float),
            working=None if working is None else np.asarray(working),
        ),
    )


def _meter(fault, n_robots=2, n_sensors=2):
    schedule = FaultSchedule((fault,), n_robots, n_sensors, np.random.default_rng(0), rate=1.0)
    return schedule, RecoveryMeter(schedule, rate=1.0)


def test_settling_is_the_first_tick_from_which_the_level_stays_in_the_band():
    levels = np.array([1.0, 3.0, 3.0, 1.0, 1.0, 1.0, 1.0])
    assert settling(levels, 2.0, 2, 0.5) == (1.5, None)  # from index 3, 3 ticks before the end
    time, reason = settling(levels, 2.0, 4, 0.5)
    assert time is None
    assert reason == "back in the band for the last 1.5 s only, less than the hold (2 s)"
    time, reason = settling(np.array([1.0, 1.0, 3.0]), 2.0, 0, 1.0)
    assert time is None and reason == "above the band (2) at the end of the run"
    # A level that never left the band recovered at once; a NaN is outside it.
    assert settling(np.ones(5), 2.0, 4, 1.0) == (0.0, None)
    assert settling(np.array([np.nan, 1.0, 1.0]), 2.0, 1, 1.0) == (1.0, None)


def test_the_level_is_a_trailing_mean_that_starts_at_the_event():
    values = np.array([5.0, 1.0, 1.0, 3.0])
    assert _trailing_mean(values, 2).tolist() == [5.0, 3.0, 1.0, 2.0]
    assert _trailing_mean(values, 1).tolist() == values.tolist()


def test_workload_cv2_is_h2_over_n_mean_squared():
    assert workload_cv2(np.array([2.0, 0.0]), None) == pytest.approx(1.0)  # H2 2 / (2 x 1)
    # Doubling every workload (or losing a robot's share evenly) leaves it alone.
    m = np.array([0.3, 0.1, 0.2])
    assert workload_cv2(2 * m, None) == pytest.approx(workload_cv2(m, None), rel=1e-12)
    assert workload_cv2(np.array([0.3, 0.1, 0.0]), np.array([True, True, False])) == (
        pytest.approx(0.02 / (2 * 0.2**2))
    )
    assert workload_cv2(np.zeros(3), None) == 0.0


def test_a_spike_that_falls_back_recovers_after_it_and_the_hold():
    # rate 1 Hz: window 2 ticks, hold 2 ticks. Baseline: mean H2 of ticks 0, 1 = 1.0.
    fault = FaultConfig(kind="links_fail", time=2.0, probability=1.0)
    schedule, meter = _meter(fault)
    for tick, h2 in enumerate([1.0, 1.0, 5.0, 1.0, 1.0, 1.0, 1.0]):
        schedule.apply(tick)
        meter(_state(tick, h2))
    event = meter.summary()["fault_events"][0]
    # Levels from tick 2: 5, 3, 1, 1, 1 -> in the band (<= 2) from tick 4 on, 2 ticks to the end.
    assert (event["baseline"], event["h2_before"], event["time"]) == (1.0, 1.0, 2.0)
    assert event["recovery_time"] == 2.0 and event["recovery_reason"] is None
    assert event["peak_ratio"] == 5.0 and event["final_ratio"] == 1.0 and event["left_band"]


def test_a_level_above_the_band_at_the_end_is_not_recovered_even_after_a_dip():
    # The old rule took the first tick at or below 2 x the tick before: tick 2 here, 0 s.
    fault = FaultConfig(kind="links_fail", time=2.0, probability=1.0, recovery_window=1.0)
    schedule, meter = _meter(fault)
    for tick, h2 in enumerate([1.0, 1.0, 1.5, 3.0, 3.0, 3.0]):
        schedule.apply(tick)
        meter(_state(tick, h2))
    event = meter.summary()["fault_events"][0]
    assert event["recovery_time"] is None
    assert event["recovery_reason"] == "above the band (2) at the end of the run"
    assert event["final_ratio"] == 3.0


def test_a_fault_at_time_zero_has_no_baseline():
    fault = FaultConfig(kind="links_fail", time=0.0, probability=1.0)
    schedule, meter = _meter(fault)
    for tick in range(4):
        schedule.apply(tick)
        meter(_state(tick, 1.0))
    event = meter.summary()["fault_events"][0]
    assert event["recovery_time"] is None
    assert event["recovery_reason"] == "no tick before the event to take a baseline from"


def test_a_sensor_drop_is_judged_against_the_same_cells_seen_by_the_surviving_sensors():
    # Sensors 0, 1 report to robot 0, sensors 2, 3 to robot 1; readings 1, 1, 1, 3. Masses
    # (2, 4): H2 2. Without sensor 3 the same cells give (2, 1): H2 0.5, a ratio of 1/4; the
    # window's mean H2 is 1.0, so the baseline is 0.25 (raw H2 would have kept 1.0).
    fault = FaultConfig(kind="sensors_drop", time=2.0, fraction=0.25)
    schedule, meter = _meter(fault, n_sensors=4)
    cells = dict(assignment=(0, 0, 1, 1), readings=(1.0, 1.0, 1.0, 3.0), masses=(2.0, 4.0))
    for tick, h2 in enumerate([0.8, 1.2]):
        schedule.apply(tick)
        meter(_state(tick, h2, **cells))
    schedule.apply(2)
    schedule.reporting[:] = [True, True, True, False]  # the drawn sensor, made sensor 3
    meter(_state(2, 0.3, **cells))
    event = meter.summary()["fault_events"][0]
    assert event["measure"] == "h2_same_sensors"
    assert event["h2_before"] == pytest.approx(1.0)
    assert event["baseline"] == pytest.approx(0.25, rel=1e-12)


def test_robot_faults_are_judged_by_the_workloads_spread_not_raw_h2():
    fault = FaultConfig(kind="robot_fails", time=1.0, robot=2)
    schedule, meter = _meter(fault, n_robots=3, n_sensors=3)
    for tick in range(4):
        schedule.apply(tick)
        working = schedule.working.copy()
        # Before: (1, 1, 2); after robot 2 fails its share goes to 0 and 1: (2, 2, 0).
        masses = (1.0, 1.0, 2.0) if tick < 1 else (2.0, 2.0, 0.0)
        meter(_state(tick, 0.0, masses=masses, assignment=(0, 1, 2), working=working))
    event = meter.summary()["fault_events"][0]
    assert event["measure"] == "workload_cv2"
    # (1, 1, 2): mean 4/3, H2 = 1/9 + 1/9 + 4/9 = 2/3, CV^2 = (2/3) / (3 (4/3)^2) = 1/8.
    assert event["baseline"] == pytest.approx(0.125, rel=1e-12)
    assert event["recovery_time"] == 0.0  # the two left are balanced at once
    assert event["left_band"] is False


def test_links_failing_for_good_under_consensus_is_not_recovered():
    # The example: H2 ends at ~2.7x its level before; the old rule reported 0.0 s.
    fault = "faults=[{kind='links_fail', time=15.0, probability=1.0}]"
    scenario = load_scenario("scenarios/paper-static-consensus.toml", [fault], seed=0)
    event = Simulation(scenario).run().summary()["fault_events"][0]
    assert event["recovery_time"] is None
    assert event["recovery_reason"].startswith("above the band")
    assert event["final_ratio"] > event["recovery_factor"]
