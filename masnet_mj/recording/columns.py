"""The scalar series of a recording, as columns computed from the recorder's buffered rows.

Plain numpy. Beside the raw H1, H2 and workloads, the recording holds what reads at a glance
in a plot without a log axis (Rerun's plots have none): log10 H1, log10 H2, and the workloads'
spread as min / mean / max and as the coefficient of variation std / mean (and its log10).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

#: Every scalar series, in the order they are sent.
SERIES = (
    "metrics/h1",
    "metrics/h2",
    "metrics/log10/h1",
    "metrics/log10/h2",
    "metrics/mean_centroid_distance",
    "metrics/encroaching",
    "metrics/workloads",
    "metrics/workload_summary",
    "metrics/workload_cv",
    "metrics/log10/workload_cv",
)


class Row(NamedTuple):
    """One logged tick's scalars, buffered until the series are sent."""

    tick: int
    time: float
    h1: float
    h2: float
    mean_centroid_distance: float
    encroaching: int
    #: Each robot's workload M_i. Shape (n,).
    workloads: np.ndarray


def log10(values: np.ndarray) -> np.ndarray:
    """log10 of values; NaN (a gap in the plot) where a value is not positive.

    H2 or the spread is exactly 0 only for perfectly equal workloads: -inf would stretch the
    plot's axis to nothing, a gap shows that the value left the scale.
    """
    values = np.asarray(values, dtype=float)
    positive = values > 0
    out = np.full(values.shape, np.nan)
    np.log10(values, out=out, where=positive)
    return out


def workload_cv(workloads: np.ndarray) -> np.ndarray:
    """Coefficient of variation std / mean of each row of workloads. Shape (k, n) -> (k,).

    A zero mean (no sensor above the threshold anywhere) gives NaN: the spread is undefined.
    """
    mean = workloads.mean(axis=1)
    std = workloads.std(axis=1)
    out = np.full(mean.shape, np.nan)
    np.divide(std, mean, out=out, where=mean > 0)
    return out


def columns(rows: list[Row]) -> tuple[np.ndarray, np.ndarray, dict[str, np.ndarray]]:
    """The rows as columns: ticks (k,) int64, times (k,) [s], and each series' values.

    Returns:
        ticks, times, and for each path of :data:`SERIES` its values, shape (k,) or, for the
        per-robot workloads and the min / mean / max summary, (k, n) and (k, 3).
    """
    ticks = np.array([row.tick for row in rows], dtype=np.int64)
    times = np.array([row.time for row in rows], dtype=float)
    h1 = np.array([row.h1 for row in rows], dtype=float)
    h2 = np.array([row.h2 for row in rows], dtype=float)
    workloads = np.array([row.workloads for row in rows], dtype=float).reshape(len(rows), -1)
    cv = workload_cv(workloads)
    values = {
        "metrics/h1": h1,
        "metrics/h2": h2,
        "metrics/log10/h1": log10(h1),
        "metrics/log10/h2": log10(h2),
        "metrics/mean_centroid_distance": np.array(
            [row.mean_centroid_distance for row in rows], dtype=float
        ),
        "metrics/encroaching": np.array([row.encroaching for row in rows], dtype=float),
        "metrics/workloads": workloads,
        "metrics/workload_summary": np.stack(
            [workloads.min(axis=1), workloads.mean(axis=1), workloads.max(axis=1)], axis=1
        ),
        "metrics/workload_cv": cv,
        "metrics/log10/workload_cv": log10(cv),
    }
    return ticks, times, values
