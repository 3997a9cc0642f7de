"""The job meter: time to clean and idle time, counted only while a robot works."""

from types import SimpleNamespace
from typing import cast

import numpy as np

from masnet_mj.fields.job import JobMeter
from masnet_mj.tick import TickState


def _state(t: float, readings, masses, working=None, final=False) -> TickState:
    partition = SimpleNamespace(masses=np.asarray(masses, dtype=float))
    return cast(
        TickState,
        SimpleNamespace(
            time=t,
            final=final,
            readings=np.asarray(readings, dtype=float),
            partition=partition,
            working=None if working is None else np.asarray(working),
        ),
    )


def test_idle_time_counts_working_robots_with_empty_cells_only():
    meter = JobMeter(3, 0.5)
    meter(_state(0.0, [0.2, 0.0], [0.1, 0.0, 0.0]))
    # Robot 2 fails: its empty cell is no longer idle time.
    meter(_state(0.5, [0.2, 0.0], [0.1, 0.0, 0.0], working=[True, True, False]))
    meter(_state(1.0, [0.0, 0.0], [0.0, 0.0, 0.0], working=[True, True, False], final=True))
    summary = meter.summary()
    assert summary["idle_time"] == [0.0, 1.0, 0.5]
    assert summary["time_to_clean"] == 1.0


def test_a_run_that_gets_dirty_again_has_no_time_to_clean():
    meter = JobMeter(1, 0.1)
    meter(_state(0.0, [0.0], [0.0]))
    meter(_state(0.1, [0.3], [0.3], final=True))
    assert meter.summary()["time_to_clean"] is None
