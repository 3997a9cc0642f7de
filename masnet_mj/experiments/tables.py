"""A sweep's tables: ``runs.csv``, ``aggregate.csv``, ``paired.csv``, ``paired_aggregate.csv``.

Rows follow the tasks' order (scenario order given, grid point order, seed), never the order
in which runs finished, so a sweep's tables do not depend on ``--jobs`` or the backend. Empty
cells stand for missing values (a failed run's figures, a non-finite number, an interval of
fewer than two values).
"""

from __future__ import annotations

import csv
import io
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from masnet_mj.experiments.spec import SweepSpec, Task
from masnet_mj.experiments.stats import STAT_COLUMNS, describe
from masnet_mj.output import write_atomic

#: The figures ``paired.csv`` lists first; any other number in both summaries follows.
PAIRED_FIRST = ("h1_tail_mean", "h2_tail_mean", "mean_centroid_distance_final")
#: Summary numbers that are not figures of merit: never aggregated or paired.
NOT_FIGURES = ("seed",)


def fixed_columns(grid_keys: Sequence[str]) -> list[str]:
    """The first columns of ``runs.csv``, before the summary's scalars."""
    return ["run_id", "scenario", *grid_keys, "seed", "status", "reason", "folder"]


def runs_rows(
    spec: SweepSpec, tasks: list[Task], records: dict[str, dict[str, Any]]
) -> tuple[list[str], list[dict[str, Any]]]:
    """The columns and rows of ``runs.csv``, one row per task, in the tasks' order."""
    fixed = fixed_columns(spec.grid_keys)
    extra: dict[str, None] = {}  # an ordered set: first appearance
    rows = []
    for task in tasks:
        rec = records[task.run_id]
        row: dict[str, Any] = {"run_id": task.run_id, "scenario": task.scenario}
        row.update(dict(task.point))
        row.update(
            seed=task.seed,
            status=rec["status"],
            reason=rec["reason"],
            folder=f"runs/{task.run_id}" if rec["has_folder"] else "",
        )
        for key, value in rec["summary"].items():
            if key not in fixed:
                row[key] = value
                extra.setdefault(key)
        rows.append(row)
    columns = fixed + list(extra)
    return columns, [{c: row.get(c) for c in columns} for row in rows]


def is_number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def _groups(
    rows: list[dict[str, Any]], grid_keys: Sequence[str]
) -> dict[tuple[Any, ...], list[dict[str, Any]]]:
    """Complete rows by (scenario, grid values), in order of first appearance."""
    groups: dict[tuple[Any, ...], list[dict[str, Any]]] = {}
    for row in rows:
        if row["status"] == "complete":
            key = (row["scenario"], *(row[k] for k in grid_keys))
            groups.setdefault(key, []).append(row)
    return groups


def aggregate_rows(
    rows: list[dict[str, Any]], grid_keys: Sequence[str], value_column: str | None = None
) -> tuple[list[str], list[dict[str, Any]]]:
    """Statistics per scenario × grid point × figure over the complete runs.

    Args:
        rows: ``runs.csv`` rows (figures as columns), or ``paired.csv`` rows with
            ``value_column`` naming the column that holds the value of the row's ``metric``.
        grid_keys: The grid's keys.
        value_column: See ``rows``.
    """
    columns = ["scenario", *grid_keys, "metric", *STAT_COLUMNS]
    out = []
    for key, members in _groups(rows, grid_keys).items():
        series: dict[str, list[float]] = {}
        for row in members:
            pairs = (
                [(row["metric"], row[value_column])]
                if value_column is not None
                else [(k, v) for k, v in row.items() if k not in grid_keys]
            )
            for metric, value in pairs:
                if metric in NOT_FIGURES or not (is_number(value) or value is None):
                    continue
                values = series.setdefault(metric, [])
                if value is not None:
                    values.append(float(value))
        for metric, values in series.items():
            if not values:  # never a finite number here (a reason string, always None)
                continue
            out.append(dict(zip(columns, [*key, metric], strict=False)) | describe(values))
    return columns, out


def paired_rows(
    rows: list[dict[str, Any]],
    grid_keys: Sequence[str],
    baseline: str,
    ignored: Sequence[str] = (),
) -> tuple[list[str], list[dict[str, Any]]]:
    """Per seed, each figure of a scenario over the baseline's at the same grid point and seed.

    Only pairs where both runs completed; the ratio is empty where the baseline's value is 0.
    The grid keys ``ignored`` (that do not affect the baseline, and are empty in its rows) do
    not count: one baseline run pairs with the runs at every value of them.
    """
    columns = ["scenario", *grid_keys, "seed", "metric", "value", "baseline_value", "ratio"]
    matched = [k for k in grid_keys if k not in ignored]
    by_point = {
        (*(row[k] for k in matched), row["seed"]): row
        for row in rows
        if row["scenario"] == baseline and row["status"] == "complete"
    }
    out = []
    for row in rows:
        base = by_point.get((*(row[k] for k in matched), row["seed"]))
        if row["scenario"] == baseline or row["status"] != "complete" or base is None:
            continue
        fixed = fixed_columns(grid_keys)
        shared = [
            k
            for k in row
            if k not in fixed
            and k not in NOT_FIGURES
            and is_number(row[k])
            and is_number(base.get(k))
        ]
        shared.sort(key=lambda k: PAIRED_FIRST.index(k) if k in PAIRED_FIRST else len(PAIRED_FIRST))
        for metric in shared:
            value, reference = row[metric], base[metric]
            ratio = float(value) / reference if reference != 0 else None  # no ratio to a zero
            out.append(
                {"scenario": row["scenario"], **{k: row[k] for k in grid_keys}, "seed": row["seed"]}
                | {"metric": metric, "value": value, "baseline_value": reference, "ratio": ratio}
                | {"status": "complete"}
            )
    return columns, out


def csv_text(columns: Sequence[str], rows: list[dict[str, Any]]) -> str:
    """A CSV document: empty cells for None, exact reprs for floats."""
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(columns)
    for row in rows:
        writer.writerow([_cell(row.get(c)) for c in columns])
    return buffer.getvalue()


def _cell(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, float):
        return repr(value) if value == value and abs(value) != float("inf") else ""
    return str(value)


def write_table(path: Path, columns: Sequence[str], rows: list[dict[str, Any]]) -> None:
    """Write a table atomically."""
    write_atomic(path, csv_text(columns, rows))
