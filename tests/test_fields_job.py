"""The job meter: time to clean, and idle time counted only while a robot works, until clean."""

from types import SimpleNamespace
from typing import cast

import numpy as np
import pytest

from masnet_mj.fields.job import JobMeter
from masnet_mj.tick import TickState


def _state(tick: int, readings, masses, working=None, final=False, period=0.5) -> TickState:
    partition = SimpleNamespace(masses=np.asarray(masses, dtype=float))
    return cast(
        TickState,
        SimpleNamespace(
            tick=tick,
            time=tick * period,
            final=final,
            readings=np.asarray(readings, dtype=float),
            partition=partition,
            working=None if working is None else np.asarray(working),
        ),
    )


def test_idle_time_counts_working_robots_with_empty_cells_only():
    meter = JobMeter(3, 0.5)
    meter(_state(0, [0.2, 0.0], [0.1, 0.0, 0.0]))
    # Robot 2 fails: its empty cell is no longer idle time.
    meter(_state(1, [0.2, 0.0], [0.1, 0.0, 0.0], working=[True, True, False]))
    meter(_state(2, [0.0, 0.0], [0.0, 0.0, 0.0], working=[True, True, False], final=True))
    summary = meter.summary()
    assert summary["idle_time"] == [0.0, 1.0, 0.5]
    assert summary["time_to_clean"] == 1.0
    assert summary["job_time"] == 1.0
    assert summary["idle_fraction"] == [0.0, 1.0, 0.5]


def test_idle_time_stops_when_the_job_is_clean():
    # Dirty for ticks 0-3 (the job: 4 periods, 2 s), clean from tick 4 on; robot 0 always
    # holds gas until clean, robot 1 is idle in periods 1 and 3, then everybody is idle.
    meter = JobMeter(2, 0.5)
    for tick in range(10):
        dirty = tick < 4
        masses = [0.2, 0.0 if tick in (1, 3) else 0.1] if dirty else [0.0, 0.0]
        meter(_state(tick, [0.3 if dirty else 0.0], masses, final=tick == 9))
    summary = meter.summary()
    assert summary["time_to_clean"] == 2.0 and summary["job_time"] == 2.0
    # Counted over the whole run, robot 1 would have 2 + 5 = 7 idle periods (3.5 s).
    assert summary["idle_time"] == [0.0, 1.0]
    assert summary["idle_fraction"] == [0.0, 0.5]
    assert summary["idle_fraction_mean"] == pytest.approx(0.25)


def test_a_dirty_run_counts_its_whole_length_as_the_job():
    meter = JobMeter(1, 0.5)
    for tick in range(5):
        meter(_state(tick, [0.0 if tick == 2 else 0.3], [0.0], final=tick == 4))
    summary = meter.summary()
    assert summary["time_to_clean"] is None
    assert summary["job_time"] == 2.0
    assert summary["idle_time"] == [2.0] and summary["idle_fraction"] == [1.0]


def test_a_job_clean_from_the_start_has_no_idle_fraction():
    meter = JobMeter(2, 0.5)
    for tick in range(3):
        meter(_state(tick, [0.0], [0.0, 0.0], final=tick == 2))
    summary = meter.summary()
    assert summary["time_to_clean"] == 0.0 and summary["job_time"] == 0.0
    assert summary["idle_time"] == [0.0, 0.0]
    assert summary["idle_fraction"] is None and summary["idle_fraction_mean"] is None


def test_a_run_that_gets_dirty_again_has_no_time_to_clean():
    meter = JobMeter(1, 0.1)
    meter(_state(0, [0.0], [0.0], period=0.1))
    meter(_state(1, [0.3], [0.3], final=True, period=0.1))
    assert meter.summary()["time_to_clean"] is None
