"""The spread of a figure over seeds: median, quartiles, mean and its bootstrap interval."""

from __future__ import annotations

import warnings
from collections.abc import Sequence

import numpy as np
from scipy import stats

#: Columns of :func:`describe`, in ``aggregate.csv`` order.
STAT_COLUMNS = ("n", "median", "q1", "q3", "mean", "ci_low", "ci_high")
#: Confidence level of the interval of the mean.
CONFIDENCE = 0.95
#: Bootstrap resamples; the fixed seed makes the interval the same on every run.
RESAMPLES = 9999
BOOTSTRAP_SEED = 0


def describe(values: Sequence[float]) -> dict[str, float | int | None]:
    """``n``, median, quartiles, mean and a 95 % bootstrap confidence interval of the mean.

    Args:
        values: Finite values (one per seed). Shape (n,).

    Returns:
        The statistics; the interval is None for fewer than two values, and collapses to the
        value when all values are equal (no resample differs; BCa is undefined there).
    """
    data = np.asarray(values, dtype=float)
    n = int(data.size)
    if n == 0:
        return dict.fromkeys(STAT_COLUMNS, None) | {"n": 0}
    q1, median, q3 = (float(v) for v in np.percentile(data, [25, 50, 75]))
    mean = float(np.mean(data))
    low: float | None = None
    high: float | None = None
    if n >= 2 and np.all(data == data[0]):
        low = high = mean
    elif n >= 2:
        low, high = _interval(data)
    return {
        "n": n,
        "median": median,
        "q1": q1,
        "q3": q3,
        "mean": mean,
        "ci_low": low,
        "ci_high": high,
    }


def _interval(data: np.ndarray) -> tuple[float, float]:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # BCa's warnings on tiny samples: the fallback below
        result = stats.bootstrap(
            (data,),
            np.mean,
            confidence_level=CONFIDENCE,
            n_resamples=RESAMPLES,
            random_state=np.random.default_rng(BOOTSTRAP_SEED),
        )
        low, high = result.confidence_interval
        if not (np.isfinite(low) and np.isfinite(high)):
            # BCa is undefined when almost every resample has the same mean (two values,
            # one outlier); the percentile interval is always defined.
            result = stats.bootstrap(
                (data,),
                np.mean,
                confidence_level=CONFIDENCE,
                n_resamples=RESAMPLES,
                method="percentile",
                random_state=np.random.default_rng(BOOTSTRAP_SEED),
            )
            low, high = result.confidence_interval
    return float(low), float(high)
