"""The spread of a figure over seeds: median, quartiles, mean and its bootstrap interval.

The interval is scipy's BCa bootstrap of the mean (bias-corrected and accelerated), 9999
resamples from a fixed seed. BCa's ends are not finite when its acceleration (a ratio of
jackknife sums of cubes and squares) is 0/0 or overflows, as for values near the float range's
ends ([0, 0, 1e-300]: the squares underflow to 0; [1e300, 1e300, 1]: the cubes overflow), or
when its bias correction is infinite (no resample's mean below the sample's). Then, and only
then, the interval is the **percentile** bootstrap from the same seed (the 2.5 % and 97.5 %
quantiles of the resampled means): always defined, not corrected for bias or skew. All values
equal: the interval is the value. Said to readers in ``docs/metrics.md`` and ``docs/sweeps.md``.
"""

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
        The statistics; the interval is None for fewer than two values, collapses to the
        value when all values are equal (no resample differs; BCa is undefined there), and is
        the percentile interval where BCa's is not finite (see the module docstring).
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
    """The BCa interval of the mean, or the percentile interval where BCa's is not finite."""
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
            # BCa's acceleration is 0/0 or overflows (see the module docstring); the
            # percentile interval is always defined.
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
