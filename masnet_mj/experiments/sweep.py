"""A whole sweep: its spec built from what the user gave, its runs, its tables.

``DIR/sweep.json`` (the spec and provenance) is written first, then each run into
``DIR/runs/<run_id>/``, then ``runs.csv`` and ``aggregate.csv`` (and, with a baseline,
``paired.csv`` and ``paired_aggregate.csv``), also after a stop signal, over what ran: a
second sweep into the same ``DIR`` resumes: a run folder holding the task's own run, complete,
is reused. One holding an earlier run of other settings (another ``--duration``, ``--set`` or
scenario file under the same run id) is never replaced silently: the sweep is refused before
anything is written, unless ``replace`` (``--replace``) is given.

Exit status (:attr:`SweepOutcome.exit_status`): 0 if every run completed; 3 if some diverged
or failed (bad input for a grid point, a world that cannot be built); 128 + the signal if the
sweep was stopped.
"""

from __future__ import annotations

import contextlib
import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from masnet_mj import stopping
from masnet_mj.exceptions import MasnetError
from masnet_mj.experiments import backends
from masnet_mj.experiments.runner import folder_summary, load_task, record, scalars
from masnet_mj.experiments.spec import (
    SweepSpec,
    Task,
    ignored_keys,
    label_scenarios,
    parse_grid,
    parse_seeds,
)
from masnet_mj.experiments.tables import aggregate_rows, paired_rows, runs_rows, write_table
from masnet_mj.output import (
    EarlierRun,
    Transaction,
    earlier_run,
    json_text,
    probe_folder,
    provenance,
    write_atomic,
    writing,
)
from masnet_mj.scenario import SECTIONS, Scenario, load_scenario, resolve_scenario
from masnet_mj.scenario.algorithms import algorithm_traits
from masnet_mj.scenario.values import public_fields

EXIT_OK = 0
EXIT_SOME_FAILED = 3


@dataclass(frozen=True)
class SweepOutcome:
    """What a sweep did.

    Attributes:
        columns: The columns of ``runs.csv``.
        rows: Its rows, one per run, values as Python objects (None for empty cells).
        signum: The signal that stopped the sweep, or None.
        reused: How many runs were complete in their folders already, and not run again.
        replaced: The run ids whose folders held an earlier run of other settings, replaced
            (``replace``).
    """

    columns: list[str]
    rows: list[dict[str, Any]]
    signum: int | None
    reused: int = 0
    replaced: tuple[str, ...] = ()

    @property
    def exit_status(self) -> int:
        if self.signum is not None:
            return stopping.exit_status(self.signum)
        if any(row["status"] != "complete" for row in self.rows):
            return EXIT_SOME_FAILED
        return EXIT_OK


def build_spec(
    scenarios: Sequence[str | Path],
    seeds: str | Sequence[int],
    grid: Sequence[str] = (),
    overrides: Sequence[str] = (),
    duration: float | None = None,
    baseline: str | Path | None = None,
) -> SweepSpec:
    """The spec of a sweep; each scenario is loaded once (with ``overrides``) for its name.

    Raises:
        MasnetError: A scenario that does not load, a bad ``--seeds`` or ``--grid``.
    """
    if not scenarios:
        raise MasnetError("sweep: no scenario given")
    seed_list = parse_seeds(seeds) if isinstance(seeds, str) else [int(s) for s in seeds]
    if not seed_list:
        raise MasnetError("--seeds: no seed given")
    grid_items = parse_grid(list(grid))
    for key, _ in grid_items:
        _check_key(key)
    paths = [resolve_scenario(given) for given in scenarios]
    base_path = resolve_scenario(baseline) if baseline is not None else None
    base_index = None
    if base_path is not None:
        same = [i for i, p in enumerate(paths) if p.resolve() == base_path.resolve()]
        base_index = same[0] if same else len(paths)
        if not same:
            paths.append(base_path)
    loaded = [load_scenario(p, overrides, duration=duration) for p in paths]
    labels = label_scenarios([(s.name, p) for s, p in zip(loaded, paths, strict=True)])
    ignores: tuple[str, ...] = ()
    if base_index is not None:
        reads = algorithm_traits(loaded[base_index].policy.algorithm).reads
        ignores = ignored_keys([key for key, _ in grid_items], reads)
    return SweepSpec(
        scenarios=tuple(labels),
        seeds=tuple(seed_list),
        grid=tuple((key, tuple(values)) for key, values in grid_items),
        overrides=tuple(overrides),
        duration=duration,
        baseline=labels[base_index][0] if base_index is not None else None,
        baseline_ignores=ignores,
    )


def _check_key(key: str) -> None:
    """A grid key names a scenario key (else every run would fail for the same reason)."""
    section, _, name = key.rpartition(".")
    if section and section not in SECTIONS:
        raise MasnetError(f"--grid {key}: unknown section. Available: {', '.join(SECTIONS)}")
    names = [f.name for f in public_fields(SECTIONS[section] if section else Scenario)]
    if name not in names:
        raise MasnetError(f"--grid {key}: unknown key. Available keys: {', '.join(names)}")


def run_sweep(
    spec: SweepSpec,
    out: Path,
    *,
    jobs: int | None = None,
    backend: str = "local",
    ray_address: str | None = None,
    progress: bool = False,
    replace: bool = False,
) -> SweepOutcome:
    """Run every task of ``spec`` not yet complete in ``out``, then write the tables.

    Args:
        replace: Replace the runs of other settings that the tasks' folders hold (else the
            sweep is refused if there is one).

    Raises:
        MasnetError: ``out`` cannot be written, an unknown backend, Ray missing, or ``out``
            holds earlier runs of other settings under the tasks' run ids (without
            ``replace``).
    """
    backends.refuse_in_worker_start_up()
    if backend not in backends.BACKENDS:
        raise MasnetError(
            f"--backend {backend}: unknown backend. Available: {', '.join(backends.BACKENDS)}"
        )
    if jobs is not None and jobs < 1:
        raise MasnetError(f"--jobs: must be at least 1, got {jobs}")
    if backend == "ray":
        backends.ray_module()  # fails now, before any file is written
        backends.check_address(ray_address)
    jobs = jobs or backends.default_jobs()
    probe_folder(out, "--out")
    # One sweep per folder: a second is refused. The sweep's own files are written one by one
    # (each atomically) and its runs each in a transaction of its own: nothing to stage.
    lock = Transaction(out, "--out")
    lock.open(stage=False)
    try:
        tasks = spec.tasks()
        replaced = _other_runs(tasks, out)  # under the lock: no other sweep changes them
        if replaced and not replace:
            run_id, earlier = replaced[0]
            raise MasnetError(
                f"--out {out}: holds {len(replaced)} earlier run(s) of other settings under "
                f"this sweep's run ids (runs/{run_id}: {earlier.what_differs()}); give "
                "another --out, or --replace to replace them"
            )
        outcome = _sweep(spec, tasks, out, jobs, backend, ray_address, progress)
    finally:
        lock.release()
    return dataclasses.replace(outcome, replaced=tuple(run_id for run_id, _ in replaced))


def _other_runs(tasks: list[Task], out: Path) -> list[tuple[str, EarlierRun]]:
    """The tasks whose folders hold an earlier run of another resolved scenario."""
    found = []
    for task in tasks:
        folder = out / "runs" / task.run_id
        if not (folder / "summary.json").is_file():
            continue
        try:
            scenario = load_task(task)
        except MasnetError:  # the task fails as it runs; its folder is not replaced
            continue
        earlier = earlier_run(folder, scenario)
        if earlier is not None and not earlier.same:
            found.append((task.run_id, earlier))
    return found


def _sweep(
    spec: SweepSpec,
    tasks: list[Task],
    out: Path,
    jobs: int,
    backend: str,
    ray_address: str | None,
    progress: bool,
) -> SweepOutcome:
    document = spec.document() | {"backend": backend, "jobs": jobs, "ray_address": ray_address}
    with writing(f"--out {out}"):
        write_atomic(out / "sweep.json", json_text(document | {"provenance": provenance()}))
    runs_dir = str((out / "runs").resolve())
    records: dict[str, dict[str, Any]] = {}
    signum = _execute(tasks, runs_dir, jobs, backend, ray_address, records, progress)
    for task in tasks:
        if task.run_id not in records:
            records[task.run_id] = _not_recorded(task, Path(runs_dir))
    columns, rows = runs_rows(spec, tasks, records)
    with stopping.deferred() as held, writing(f"--out {out}"):
        write_tables(out, spec, columns, rows)
    reused = sum(bool(rec.get("resumed")) for rec in records.values())
    return SweepOutcome(
        columns, rows, signum if signum is not None else next(iter(held), None), reused
    )


def _execute(
    tasks: list[Task],
    runs_dir: str,
    jobs: int,
    backend: str,
    ray_address: str | None,
    records: dict[str, dict[str, Any]],
    progress: bool,
) -> int | None:
    from tqdm import tqdm

    bar = tqdm(total=len(tasks), unit="run", desc="sweep", disable=None if progress else True)

    def done(task: Task, rec: dict[str, Any]) -> None:
        records[task.run_id] = rec
        bar.update(1)
        bad = sum(r["status"] != "complete" for r in records.values())
        if bad:
            bar.set_postfix(not_complete=bad)

    try:
        if backend == "ray":
            return backends.run_ray(tasks, runs_dir, jobs, ray_address, done)
        return backends.run_local(tasks, runs_dir, jobs, done)
    finally:
        bar.close()


def _not_recorded(task: Task, runs_dir: Path) -> dict[str, Any]:
    """The record of a task the stopped sweep has no answer for: its folder's, or not run.

    Only a run of the task's own resolved scenario counts: the folder may hold an earlier
    sweep's run of another one (another ``--duration``, another ``--set``).
    """
    summary = None
    with contextlib.suppress(MasnetError):
        summary = folder_summary(runs_dir / task.run_id, load_task(task))
    if summary is None:
        return record(task, "interrupted", "not run: the sweep was stopped")
    status = summary["status"]
    return {**record(task, status, "stopped with the sweep", summary), "summary": scalars(summary)}


def write_tables(
    out: Path, spec: SweepSpec, columns: list[str], rows: list[dict[str, Any]]
) -> None:
    """``runs.csv``, ``aggregate.csv`` and, with a baseline, the paired tables."""
    keys = spec.grid_keys
    write_table(out / "runs.csv", columns, rows)
    write_table(out / "aggregate.csv", *aggregate_rows(rows, keys))
    if spec.baseline is not None:
        paired_columns, paired = paired_rows(rows, keys, spec.baseline, spec.baseline_ignores)
        write_table(out / "paired.csv", paired_columns, paired)
        write_table(out / "paired_aggregate.csv", *aggregate_rows(paired, keys, "ratio"))
