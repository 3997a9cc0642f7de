"""One task of a sweep run into its folder, in whatever process a backend chose.

:func:`execute` never raises for a bad task: a scenario that does not load for this grid point,
a world that cannot be built, a run that diverges, each comes back as a record with its status
and its reason, so the sweep goes on. A task whose folder already holds a complete run of the
same resolved scenario is not run again (the sweep resumes).
"""

from __future__ import annotations

import json
import signal
import tomllib
from pathlib import Path
from typing import Any

from masnet_mj.experiments.spec import Task
from masnet_mj.stopping import STOP_SIGNALS

#: The statuses of a run in ``runs.csv``.
STATUSES = ("complete", "interrupted", "diverged", "failed")


def scalars(summary: dict[str, Any]) -> dict[str, Any]:
    """The summary's scalar entries (numbers, booleans, strings; None kept as empty)."""
    return {
        key: value
        for key, value in summary.items()
        if value is None or isinstance(value, bool | int | float | str)
    }


def record(
    task: Task, status: str, reason: str | None, summary: dict[str, Any] | None = None
) -> dict[str, Any]:
    """What a backend hands back for one task (plain data: it crosses process boundaries)."""
    return {
        "run_id": task.run_id,
        "status": status,
        "reason": reason or "",
        "has_folder": summary is not None,
        "summary": scalars(summary) if summary is not None else {},
        "resumed": False,
    }


def load_task(task: Task) -> Any:
    """The task's resolved scenario.

    Raises:
        MasnetError: The scenario does not load with this task's overrides.
    """
    from masnet_mj.scenario import load_scenario, resolve_scenario

    return load_scenario(
        resolve_scenario(task.scenario_file),
        task.overrides,
        seed=task.seed,
        duration=task.duration,
    )


def completed_summary(folder: Path, scenario: Any) -> dict[str, Any] | None:
    """The summary of the complete run of ``scenario`` that ``folder`` holds, else None."""
    summary = folder_summary(folder, scenario)
    return summary if summary is not None and summary.get("status") == "complete" else None


def folder_summary(folder: Path, scenario: Any) -> dict[str, Any] | None:
    """The summary of the run of ``scenario`` (whatever its status) ``folder`` holds, else None.

    Both ``scenario.toml`` files are compared as parsed TOML: their comments (the header, the
    keys left unset) do not count, every value does. A folder holding another scenario's run
    (an earlier sweep with another ``--duration``) holds nothing of this task.
    """
    from masnet_mj.scenario import scenario_toml

    try:
        summary = json.loads((folder / "summary.json").read_text(encoding="utf-8"))
        stored = tomllib.loads((folder / "scenario.toml").read_text(encoding="utf-8"))
    except (OSError, ValueError):  # missing, half a file from an older version, not JSON
        return None
    if not isinstance(summary, dict) or summary.get("status") not in STATUSES:
        return None
    if stored != tomllib.loads(scenario_toml(scenario)):
        return None
    return summary


def execute(task: Task, runs_dir: str) -> dict[str, Any]:
    """Run ``task`` into ``runs_dir/<run_id>`` unless it is complete there; return its record.

    A stop signal (SIGINT, SIGTERM) during the run ends it after the current tick, its folder
    written and marked as interrupted.
    """
    from masnet_mj.exceptions import MasnetError

    folder = Path(runs_dir) / task.run_id
    try:
        scenario = load_task(task)
    except MasnetError as exc:
        return record(task, "failed", str(exc))
    done = completed_summary(folder, scenario)
    if done is not None:
        return {**record(task, "complete", None, done), "resumed": True}
    try:
        return _run(task, scenario, folder)
    except MasnetError as exc:
        return record(task, "failed", str(exc))
    except Exception as exc:  # a bug or a solver's error for one grid point: the sweep goes on
        return record(task, "failed", f"{type(exc).__name__}: {exc}".splitlines()[0])


def _run(task: Task, scenario: Any, folder: Path) -> dict[str, Any]:
    from masnet_mj import stopping
    from masnet_mj.output import RunFolder, provenance, ran
    from masnet_mj.simulation import Simulation

    run_folder = RunFolder(folder, provenance(task.typed()), flag="run folder")
    run_folder.open()  # the lock first: another sweep writing this run is refused
    try:
        sim = Simulation(scenario)
        run_folder.begin(sim.info)
        result = sim.run(observers=[run_folder], spill=run_folder.spill)
        if not ran(result):  # started after the sweep was stopped: the folder stays as it was
            return record(task, "interrupted", "not run: the sweep was stopped")
        with stopping.deferred():
            summary = run_folder.finish(result)
    finally:
        run_folder.release()
    reason = result.stop_reason
    if result.status == "interrupted":
        reason = f"stopped by {signal.Signals(result.stop_signal or signal.SIGINT).name}"
    return record(task, result.status, reason, summary)


def ignore_stop_signals() -> None:
    """A worker's initializer: stop signals do nothing between runs.

    A terminal's Ctrl-C reaches every worker; one between two runs must not kill it (the pool
    would break). During a run the simulation installs its own handlers, and the run ends
    interrupted, its folder written.
    """
    for signum in STOP_SIGNALS:  # SIGINT, SIGTERM and SIGHUP (a closed terminal)
        signal.signal(signum, signal.SIG_IGN)
