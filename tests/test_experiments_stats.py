"""The spread over seeds: quartiles bracket the median, the interval brackets the mean."""

from __future__ import annotations

from masnet_mj.experiments.stats import describe


def test_interval_brackets_the_mean_and_is_deterministic():
    values = [0.3, 0.1, 0.4, 0.15, 0.9, 0.26]
    first = describe(values)
    assert first["n"] == 6
    assert first["q1"] <= first["median"] <= first["q3"]
    assert first["ci_low"] < first["mean"] < first["ci_high"]
    assert describe(values) == first


def test_fewer_than_two_values_have_no_interval():
    one = describe([2.0])
    assert (one["n"], one["median"], one["ci_low"], one["ci_high"]) == (1, 2.0, None, None)
    assert describe([])["n"] == 0


def test_equal_values_have_a_collapsed_interval():
    same = describe([1.5, 1.5, 1.5])
    assert same["ci_low"] == same["ci_high"] == 1.5


def test_where_bca_is_not_finite_the_interval_is_the_percentile_bootstrap():
    import numpy as np
    from scipy import stats

    # The jackknife's squares underflow: BCa's acceleration is 0/0 and its ends NaN.
    values = [0.0, 0.0, 1e-300]
    percentile = stats.bootstrap(
        (np.array(values),),
        np.mean,
        confidence_level=0.95,
        n_resamples=9999,
        method="percentile",
        random_state=np.random.default_rng(0),
    ).confidence_interval
    row = describe(values)
    assert (row["ci_low"], row["ci_high"]) == (float(percentile.low), float(percentile.high))
    assert row["ci_low"] <= row["mean"] <= row["ci_high"]
