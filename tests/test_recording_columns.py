"""The recording's derived series: log10 with gaps, the workloads' spread."""

from __future__ import annotations

import numpy as np

from masnet_mj.recording.columns import SERIES, Row, columns, log10, workload_cv


def test_log10_leaves_a_gap_where_the_value_is_not_positive() -> None:
    out = log10(np.array([100.0, 0.0, -1.0, 1e-6]))
    np.testing.assert_array_equal(out, [2.0, np.nan, np.nan, -6.0])


def test_equal_workloads_have_zero_spread_and_a_zero_mean_none() -> None:
    cv = workload_cv(np.array([[2.0, 2.0, 2.0], [1.0, 3.0, 2.0], [0.0, 0.0, 0.0]]))
    np.testing.assert_allclose(cv[:2], np.array([0.0, np.std([1.0, 3.0, 2.0]) / 2.0]))
    assert np.isnan(cv[2])


def test_columns_hold_every_series_with_min_mean_max_of_the_workloads() -> None:
    rows = [Row(t, t / 50, 0.1, 0.01, 0.2, 1, np.array([1.0, 2.0, 6.0])) for t in range(3)]
    ticks, times, values = columns(rows)
    np.testing.assert_allclose(times, [0.0, 0.02, 0.04])
    assert set(values) == set(SERIES)
    np.testing.assert_array_equal(ticks, [0, 1, 2])
    np.testing.assert_allclose(values["metrics/log10/h2"], [-2.0] * 3)
    np.testing.assert_allclose(values["metrics/workload_summary"], [[1.0, 3.0, 6.0]] * 3)
