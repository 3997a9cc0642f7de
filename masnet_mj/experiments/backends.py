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
import sys
import threading
from collections.abc import Callable, Iterator
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from typing import Any

from masnet_mj.exceptions import MasnetError
from masnet_mj.experiments.runner import execute, ignore_stop_signals, record
from masnet_mj.experiments.spec import Task
from masnet_mj.stopping import STOP_SIGNALS, StopRequest

#: The backends, by ``--backend`` name.
BACKENDS = ("local", "ray")
#: The reason of a task whose worker died under it.
DIED = "worker process died (killed, or out of memory)"
#: The reason of a task whose worker died under it.
DIED = "worker process died (killed, or out of memory)"
#: How often a waiting sweep looks for a stop signal [s].
POLL_SECONDS = 0.2

Done = Callable[[Task, dict[str, Any]], None]


def default_jobs() -> int:
    """One worker per core."""
    return os.cpu_count() or 1


def run_local(tasks: list[Task], runs_dir: str, jobs: int, done: Done) -> int | None:
    """Run ``tasks`` in ``jobs`` worker processes; return the stop signal, or None.

    Workers are never forked from the caller (whatever threads a notebook or a progress bar
    has running): see :func:`worker_context`. A worker that dies (killed, out of memory)
    breaks its pool: the tasks that had not started go on in a new pool, and those that
    were under way run again one at a time, so that only the task that kills its worker
    fails.

    Raises:
        MasnetError: The worker processes cannot start (a script that starts a sweep at
            import time: each worker imports the script).
    """
    stop = StopRequest()
    try:
        _check_workers_start()
        remaining = list(tasks)
        while remaining and not stop.requested:
            suspects, queued = _run_pool(remaining, runs_dir, jobs, done, stop)
            if not suspects:  # broken before any was seen under way: all are suspects
                suspects, queued = queued, []
            for task in suspects:
                if stop.requested:
                    break
                if any(_run_pool([task], runs_dir, 1, done, stop)):
                    # It broke a pool of its own: this task kills its worker.
                    done(task, record(task, "failed", DIED))
            remaining = queued
    finally:
        stop.release()
    return stop.signum


#: What a worker says when the script it imports starts a sweep, and the parent's error.
UNGUARDED = (
    "sweep: the worker processes could not start; a script that runs a sweep must do so "
    'under `if __name__ == "__main__":` (each worker imports the script)'
)


def refuse_in_worker_start_up() -> None:
    """Exit with one line if this process is a worker importing the caller's script.

    A fork server's or spawned worker runs the script that started the sweep as
    ``__mp_main__`` before its first task; a sweep started there would start workers of its
    own. (``_inheriting`` is multiprocessing's own mark of that phase.)
    """
    if getattr(multiprocessing.current_process(), "_inheriting", False):
        print(f"masnet-mj: {UNGUARDED}", file=sys.stderr)
        raise SystemExit(1)


def _check_workers_start() -> None:
    """A trivial task in a pool of one: fails at once, with its reason, if no worker starts."""
    from concurrent.futures.process import BrokenProcessPool

    pool = ProcessPoolExecutor(max_workers=1, mp_context=worker_context())
    try:
        pool.submit(os.getpid).result()
    except BrokenProcessPool:
        raise MasnetError(UNGUARDED) from None
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


def _run_pool(
    tasks: list[Task], runs_dir: str, jobs: int, done: Done, stop: StopRequest
) -> tuple[list[Task], list[Task]]:
    """Run ``tasks`` in one pool until done, stopped or broken.

    Returns:
        If a worker died: the tasks under way then (the suspects) and those not started;
        else two empty lists.
    """
    from concurrent.futures.process import BrokenProcessPool

    pool = ProcessPoolExecutor(
        max_workers=jobs, mp_context=worker_context(), initializer=ignore_stop_signals
    )
    suspects: list[Task] = []
    queued: list[Task] = []
    try:
        pending: dict[Future[dict[str, Any]], Task] = {
            pool.submit(execute, task, runs_dir): task for task in tasks
        }
        running: set[Future[dict[str, Any]]] = set()
        while pending:
            finished, _ = wait(pending, timeout=POLL_SECONDS, return_when=FIRST_COMPLETED)
            for future in finished:
                task = pending.pop(future)
                if future.cancelled():
                    continue
                if isinstance(future.exception(), BrokenProcessPool):
                    (suspects if future in running else queued).append(task)
                    continue
                done(task, _outcome(future, task))
            running = {f for f in pending if f.running()}
            if stop.requested:
                for future in pending:
                    future.cancel()
                _forward(pool)
    finally:
        pool.shutdown(wait=True, cancel_futures=True)
    order = {task.run_id: k for k, task in enumerate(tasks)}
    return sorted(suspects, key=lambda t: order[t.run_id]), sorted(
        queued, key=lambda t: order[t.run_id]
    )


def worker_context() -> Any:
    """Where workers come from: a fork server that has imported the simulation, else spawn.

    The fork server (POSIX) imports MuJoCo and the package once, and each worker is forked
    from it ready to run: ``--jobs 2`` does not pay two imports. Elsewhere each worker is a
    fresh interpreter.
    """
    if "forkserver" in multiprocessing.get_all_start_methods():
        context: Any = multiprocessing.get_context("forkserver")
        context.set_forkserver_preload(["masnet_mj.experiments.runner", "masnet_mj.simulation"])
    else:
        context = multiprocessing.get_context("spawn")
    _start_helpers(context)
    return context


def _start_helpers(context: Any) -> None:
    """Start multiprocessing's helper processes with the stop signals ignored.

    The resource tracker (and the fork server) belong to the sweep's process group: a SIGHUP
    to it (a closed terminal) or a SIGTERM to it would kill them, and the pool would break
    (the tracker relaunched with tracebacks, tasks not started recorded as failed). An ignored
    signal stays ignored across their ``exec``; they still exit when the sweep does.
    """
    if threading.current_thread() is not threading.main_thread():
        return
    from multiprocessing import resource_tracker

    previous = {signum: signal.signal(signum, signal.SIG_IGN) for signum in STOP_SIGNALS}
    try:
        resource_tracker.ensure_running()
        if context.get_start_method() == "forkserver":
            from multiprocessing import forkserver

            forkserver.ensure_running()
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)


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


#: How long the check of a Ray address waits for its port [s].
CONNECT_SECONDS = 5.0


def check_address(address: str | None) -> None:
    """Fail now, in one line, if a ``HOST:PORT`` (or ``ray://HOST:PORT``) Ray address is
    malformed or its port does not answer; ``auto`` and None are Ray's to resolve.

    Ray itself retries an unreachable address for a minute or more, printing its own logs.

    Raises:
        MasnetError: ``--ray-address ADDR: ...``.
    """
    import socket

    if address is None or address == "auto":
        return
    host, _, port = address.removeprefix("ray://").rpartition(":")
    if not host or not port.isdigit() or not 0 < int(port) < 65536:
        raise MasnetError(
            f"--ray-address {address}: not a Ray address (expected auto, HOST:PORT or "
            "ray://HOST:PORT)"
        )
    try:
        socket.create_connection((host.strip("[]"), int(port)), timeout=CONNECT_SECONDS).close()
    except OSError as exc:
        reason = exc.strerror or ("timed out" if isinstance(exc, TimeoutError) else str(exc))
        raise MasnetError(f"--ray-address {address}: cannot reach Ray ({reason})") from None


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
        MasnetError: Ray is not installed, or cannot be started or reached (one line).
    """
    ray = ray_module()
    started = not ray.is_initialized()
    if started:
        try:
            if address is None:
                ray.init(num_cpus=jobs, include_dashboard=False, log_to_driver=False)
            else:
                ray.init(address=address, log_to_driver=False)
        except Exception as exc:  # Ray's own errors: ConnectionError, ValueError, RuntimeError
            where = f"--ray-address {address}" if address is not None else "--backend ray"
            reason = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
            raise MasnetError(f"{where}: cannot start or reach Ray ({reason})") from None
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
