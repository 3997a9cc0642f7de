"""Where a sweep's tasks run: local worker processes, or Ray tasks (one machine or a cluster).

Both backends run :func:`~masnet_mj.experiments.runner.execute` for every task and hand each
record to ``done`` as it arrives; results do not depend on the backend, the number of workers
or the order of completion (each run is deterministic given its scenario and seed). A stop
signal to the sweep (SIGINT, SIGTERM, SIGHUP) cancels the tasks not started and stops the
running ones after their current tick, their folders written as interrupted; the backend then
returns the signal. Tasks without a record (cancelled) are the caller's to report.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
import signal
from collections.abc import Callable, Iterator
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from typing import Any

from masnet_mj.exceptions import MasnetError
from masnet_mj.experiments.runner import execute, ignore_stop_signals, record
from masnet_mj.experiments.spec import Task
from masnet_mj.stopping import StopRequest

#: The backends, by ``--backend`` name.
BACKENDS = ("local", "ray")
#: How often a waiting sweep looks for a stop signal [s].
POLL_SECONDS = 0.2

Done = Callable[[Task, dict[str, Any]], None]


def default_jobs() -> int:
    """One worker per core."""
    return os.cpu_count() or 1


def run_local(tasks: list[Task], runs_dir: str, jobs: int, done: Done) -> int | None:
    """Run ``tasks`` in ``jobs`` worker processes; return the stop signal, or None.

    Workers are never forked from the caller (whatever threads a notebook or a progress bar
    has running): see :func:`worker_context`.
    """
    stop = StopRequest()
    pool = ProcessPoolExecutor(
        max_workers=jobs,
        mp_context=worker_context(),
        initializer=ignore_stop_signals,
    )
    try:
        pending: dict[Future[dict[str, Any]], Task] = {
            pool.submit(execute, task, runs_dir): task for task in tasks
        }
        while pending:
            finished, _ = wait(pending, timeout=POLL_SECONDS, return_when=FIRST_COMPLETED)
            for future in finished:
                task = pending.pop(future)
                if not future.cancelled():
                    done(task, _outcome(future, task))
            if stop.requested:
                for future in pending:
                    future.cancel()
                _forward(pool)
    finally:
        pool.shutdown(wait=True, cancel_futures=True)
        stop.release()
    return stop.signum


def worker_context() -> Any:
    """Where workers come from: a fork server that has imported the simulation, else spawn.

    The fork server (POSIX) imports MuJoCo and the package once, and each worker is forked
    from it ready to run: ``--jobs 2`` does not pay two imports. Elsewhere each worker is a
    fresh interpreter.
    """
    if "forkserver" in multiprocessing.get_all_start_methods():
        context = multiprocessing.get_context("forkserver")
        context.set_forkserver_preload(["masnet_mj.experiments.runner", "masnet_mj.simulation"])
        return context
    return multiprocessing.get_context("spawn")


def _outcome(future: Future[dict[str, Any]], task: Task) -> dict[str, Any]:
    try:
        return future.result()
    except Exception as exc:  # the worker died (killed, out of memory): this task failed
        return record(task, "failed", f"worker process failed ({type(exc).__name__})")


def _forward(pool: ProcessPoolExecutor) -> None:
    # A Ctrl-C at a terminal reaches the workers already; a SIGTERM to the sweep alone does
    # not. SIGTERM stops a worker's run after its tick and does nothing between runs.
    processes = getattr(pool, "_processes", None) or {}
    for process in list(processes.values()):
        try:
            os.kill(process.pid, signal.SIGTERM)
        except (ProcessLookupError, TypeError):  # already gone, or not yet started
            pass


def ray_module() -> Any:
    """The ``ray`` module.

    Raises:
        MasnetError: Ray is not installed.
    """
    try:
        import ray
    except ImportError:
        raise MasnetError(
            "--backend ray: Ray is not installed (pip install 'masnet-mj[ray]')"
        ) from None
    return ray


def run_ray(
    tasks: list[Task], runs_dir: str, jobs: int, address: str | None, done: Done
) -> int | None:
    """Run ``tasks`` as Ray tasks; return the stop signal, or None.

    Without ``address`` a local Ray instance with ``jobs`` CPUs is started (and shut down at
    the end); with one (``auto``, ``HOST:6379``, ``ray://HOST:10001``) the sweep joins that
    cluster and uses all its CPUs. On a cluster ``runs_dir`` must be a path every node sees.
    """
    with ray_session(jobs, address) as ray:
        return _run_ray_tasks(ray, tasks, runs_dir, done)


@contextlib.contextmanager
def ray_session(jobs: int, address: str | None) -> Iterator[Any]:
    """Ray, initialised for the block: a local instance of ``jobs`` CPUs, or the cluster at
    ``address``. An instance already running is used as it is, and left running.

    Raises:
        MasnetError: Ray is not installed.
    """
    ray = ray_module()
    started = not ray.is_initialized()
    if started:
        if address is None:
            ray.init(num_cpus=jobs, include_dashboard=False, log_to_driver=False)
        else:
            ray.init(address=address, log_to_driver=False)
    try:
        yield ray
    finally:
        if started:
            ray.shutdown()


def _run_ray_tasks(ray: Any, tasks: list[Task], runs_dir: str, done: Done) -> int | None:
    remote = ray.remote(num_cpus=1, max_retries=0)(execute)
    stop = StopRequest()
    try:
        refs = {remote.remote(task, runs_dir): task for task in tasks}
        cancelled = False
        while refs:
            ready, _ = ray.wait(list(refs), num_returns=1, timeout=POLL_SECONDS)
            for ref in ready:
                task = refs.pop(ref)
                try:
                    done(task, ray.get(ref))
                except ray.exceptions.TaskCancelledError:
                    pass  # reported by the caller as not run, or interrupted
                except ray.exceptions.RayError as exc:
                    done(task, record(task, "failed", f"Ray task failed ({type(exc).__name__})"))
            if stop.requested and not cancelled:
                for ref in refs:
                    ray.cancel(ref)  # a running task gets SIGINT: its run stops after its tick
                cancelled = True
    finally:
        stop.release()
    return stop.signum
