"""Writing a run's files: ``summary.json`` and ``metrics.csv``, atomically.

Each file is written beside its final name and renamed into place, so an output folder never
holds a half-written file.
"""

from __future__ import annotations

import csv
import io
import json
import os
import tempfile
from pathlib import Path
from typing import Any

from masnet_mj.exceptions import OutputError
from masnet_mj.result import RunResult


def check_writable(out_dir: Path) -> None:
    """Fail before a run if ``out_dir`` cannot be created or written.

    Nothing is created: the nearest existing ancestor must be a writable folder.

    Raises:
        OutputError: One line naming the path and the reason.
    """
    path = out_dir.resolve()
    if path.exists() and not path.is_dir():
        raise OutputError(f"{out_dir}: exists and is not a folder")
    _check_creatable(out_dir, path)


def check_file_writable(path: Path) -> None:
    """Fail before a run if the file ``path`` (e.g. ``--rrd``) cannot be created or replaced.

    Nothing is created: the file must be writable if it exists, else its nearest existing
    ancestor must be a writable folder.

    Raises:
        OutputError: One line naming the path and the reason.
    """
    resolved = path.resolve()
    if resolved.is_dir():
        raise OutputError(f"{path}: is a folder")
    if resolved.exists():
        if not os.access(resolved, os.W_OK):
            raise OutputError(f"{path}: is not writable")
        return
    _check_creatable(path, resolved.parent)


def _check_creatable(shown: Path, folder: Path) -> None:
    """``folder`` exists as a writable folder, or its nearest existing ancestor is one."""
    probe = folder
    while not probe.exists():
        probe = probe.parent
    if not probe.is_dir():
        raise OutputError(f"{shown}: {probe} is not a folder")
    if not os.access(probe, os.W_OK | os.X_OK):
        raise OutputError(f"{shown}: {probe} is not writable")


def write_atomic(path: Path, text: str) -> None:
    """Write text to path through a temporary file in the same folder and a rename."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8", newline="") as handle:
            handle.write(text)
        # mkstemp makes the file private (0600); give it the mode an ordinary write would.
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def metrics_csv(result: RunResult) -> str:
    """One row per control tick: t, h1, h2, mean_centroid_distance, workload_00, ..."""
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    n = result.workloads.shape[1]
    columns = result.series
    writer.writerow(
        ["t", "h1", "h2", "mean_centroid_distance"]
        + [f"workload_{i:02d}" for i in range(n)]
        + list(columns)
    )
    for k, t in enumerate(result.times):
        writer.writerow(
            [
                repr(float(t)),
                repr(float(result.h1[k])),
                repr(float(result.h2[k])),
                repr(float(result.mean_centroid_distance[k])),
            ]
            + [repr(float(w)) for w in result.workloads[k]]
            + [repr(values[k].item()) for values in columns.values()]
        )
    return buffer.getvalue()


def write_run(result: RunResult, out_dir: Path) -> dict[str, Any]:
    """Write ``summary.json`` and ``metrics.csv`` into out_dir; return the summary."""
    summary = result.summary()
    write_atomic(out_dir / "metrics.csv", metrics_csv(result))
    write_atomic(out_dir / "summary.json", json.dumps(summary, indent=2) + "\n")
    return summary
