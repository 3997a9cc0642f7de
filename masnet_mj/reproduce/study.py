"""The paper's study as a list of runs, and a small runner: :func:`run_study`.

Each task is one (scenario variant, seed) and runs into ``OUT/runs/<variant>__seed<NNNN>/``,
a run folder written exactly as ``masnet-mj run`` writes it. The runner is one function so that
a sweep runner can take its place.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path
from typing import Any

#: The study's scenario variants: name -> (shipped scenario, ``--set`` overrides).
VARIANTS: dict[str, tuple[str, tuple[str, ...]]] = {
    "cvt": ("paper-static-cvt", ()),
    "consensus": ("paper-static-consensus", ()),
    "dynamic": ("paper-dynamic-consensus", ()),
    "cvt-exact": ("paper-static-cvt", ("policy.algorithm=cvt-exact",)),
    "complete-graph": ("paper-static-consensus", ("policy.graph=complete",)),
}


@dataclass(frozen=True)
class Task:
    """One run of the study.

    Attributes:
        variant: A key of :data:`VARIANTS`.
        seed: The scenario's seed.
        duration: Simulated time [s], or None for the scenario's own.
    """

    variant: str
    seed: int
    duration: float | None = None

    @property
    def folder_name(self) -> str:
        """``<variant>__seed<NNNN>``."""
        return f"{self.variant}__seed{self.seed:04d}"

    def overrides(self) -> list[str]:
        """The overrides as ``masnet-mj run`` would record them."""
        given = [f"--set {item}" for item in VARIANTS[self.variant][1]]
        given.append(f"--seed {self.seed}")
        if self.duration is not None:
            given.append(f"--duration {self.duration}")
        return given


def paper_tasks(seeds: int | Sequence[int], duration: float | None = None) -> list[Task]:
    """Every variant over ``seeds``: a list (``parse_seeds("0-4,10")``), or N for 0 .. N - 1."""
    chosen = range(seeds) if isinstance(seeds, int) else list(seeds)
    return [Task(variant, seed, duration) for variant in VARIANTS for seed in chosen]


def run_task(task: Task, out: Path) -> dict[str, Any]:
    """Run one task into ``out/runs/<folder_name>``; returns its summary.

    A folder that already holds a complete summary with the same overrides is not run again.
    """
    from masnet_mj.output import RunFolder, provenance
    from masnet_mj.scenario import load_scenario, resolve_scenario
    from masnet_mj.simulation import Simulation

    folder_path = out / "runs" / task.folder_name
    done = _finished_summary(folder_path, task)
    if done is not None:
        return done
    name, overrides = VARIANTS[task.variant]
    scenario = load_scenario(
        resolve_scenario(name), overrides, seed=task.seed, duration=task.duration
    )
    sim = Simulation(scenario)
    folder = RunFolder(folder_path, provenance(task.overrides()))
    folder.begin(sim.info)
    result = sim.run(observers=[folder], progress=False, spill=folder.spill)
    summary: dict[str, Any] = folder.finish(result)
    return summary


def _finished_summary(folder: Path, task: Task) -> dict[str, Any] | None:
    path = folder / "summary.json"
    if not path.is_file():
        return None
    summary: dict[str, Any] = json.loads(path.read_text())
    same = summary.get("provenance", {}).get("overrides") == task.overrides()
    return summary if same and summary.get("status") == "complete" else None


def run_study(
    tasks: Sequence[Task],
    out: Path,
    jobs: int = 1,
    backend: str = "local",
    ray_address: str | None = None,
    progress: bool = False,
) -> list[dict[str, Any]]:
    """Run ``tasks`` into ``out/runs/``; summaries in task order.

    Args:
        tasks: The runs.
        out: The study's folder.
        jobs: Worker processes (local), or CPUs of a local Ray instance.
        backend: ``"local"`` (processes on this machine) or ``"ray"`` (Ray tasks).
        ray_address: A Ray cluster to join (``auto``, ``HOST:6379``); None starts one here.
        progress: Show a progress bar of the runs done, with the time left (tqdm, on stderr,
            as the sweep's; off when stderr is not a terminal).
    """
    from tqdm import tqdm

    with tqdm(total=len(tasks), unit="run", desc="reproduce", disable=None if progress else True,
              ) as bar:  # fmt: skip
        if backend == "ray":
            return _run_ray(tasks, out, jobs, ray_address, bar)
        if jobs <= 1:
            summaries = []
            for task in tasks:
                summaries.append(run_task(task, out))
                bar.update(1)
            return summaries
        with ProcessPoolExecutor(max_workers=jobs) as pool:
            futures = [pool.submit(run_task, task, out) for task in tasks]
            # The bar counts runs as they finish, in any order; the summaries keep the tasks'.
            for _ in as_completed(futures):
                bar.update(1)
            return [future.result() for future in futures]


def _run_ray(
    tasks: Sequence[Task], out: Path, jobs: int, address: str | None, bar: Any
) -> list[dict[str, Any]]:
    """The tasks as Ray tasks, in the sweep's Ray session."""
    from masnet_mj.experiments.backends import ray_session

    with ray_session(jobs, address) as ray:
        remote = ray.remote(num_cpus=1, max_retries=0)(run_task)
        refs = [remote.remote(task, out) for task in tasks]
        summaries = []
        for ref in refs:
            summaries.append(ray.get(ref))
            bar.update(1)
        return summaries


__all__ = ["VARIANTS", "Task", "paper_tasks", "run_study", "run_task"]
