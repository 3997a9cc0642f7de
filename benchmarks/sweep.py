"""Benchmark of ``masnet-mj sweep``: parallel speed-up, and the Ray backend's overhead per run.

    python benchmarks/sweep.py            # the figures of docs/sweeps.md, a few minutes
    python benchmarks/sweep.py --quick    # 1 s runs, one repeat

Prints ONE JSON object on stdout (progress goes to stderr):

- ``speedup``: wall time of the 3 shipped scenarios × 10 seeds (5 s simulated each) with
  ``--jobs 1`` over ``--jobs 2``, the two measured alternately (``repeats`` times, medians).
  Worker start-up (spawned interpreters importing MuJoCo) is counted: it is part of a sweep.
- ``ray_overhead_per_run_s``: (Ray - local) wall time of the same 30 runs at 0.2 s simulated
  each, divided by 30: ``with_start`` counts starting and stopping the local Ray instance, as
  ``--backend ray`` does; ``warm`` reuses an instance started beforehand (as on a cluster).

- ``parallel_capacity``: how many cores two processes actually get, from a pure-Python busy
  loop run alone and then twice at once (2.0 on two idle cores): the ceiling of ``speedup``
  on a shared machine.

``machine`` records the core count and the load average at the start and end: the machine
may be shared.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from masnet_mj.experiments import SweepSpec, build_spec, run_sweep

SCENARIOS = ["paper-static-cvt", "paper-static-consensus", "paper-dynamic-consensus"]


def _timed(spec: SweepSpec, jobs: int, backend: str = "local") -> float:
    with tempfile.TemporaryDirectory() as out:
        started = time.perf_counter()
        outcome = run_sweep(spec, Path(out), jobs=jobs, backend=backend)
        wall = time.perf_counter() - started
    if outcome.exit_status != 0:
        raise SystemExit(f"benchmark sweep failed: exit status {outcome.exit_status}")
    return wall


def _busy(_: int = 0) -> float:
    started = time.perf_counter()
    total = 0
    for i in range(10_000_000):
        total += i
    return time.perf_counter() - started


def parallel_capacity() -> float:
    """2 x (time alone) / (time of the slower of two at once)."""
    import multiprocessing

    alone = _busy()
    with multiprocessing.get_context("spawn").Pool(2) as pool:
        together = max(pool.map(_busy, [0, 1]))
    return 2 * alone / together


def speedup(duration: float, repeats: int) -> dict[str, Any]:
    spec = build_spec(SCENARIOS, "0-9", duration=duration)
    one, two = [], []
    for k in range(repeats):
        print(f"speed-up, repeat {k + 1}/{repeats}", file=sys.stderr)
        one.append(_timed(spec, 1))
        two.append(_timed(spec, 2))
    jobs1, jobs2 = statistics.median(one), statistics.median(two)
    return {
        "runs": 30,
        "duration_s": duration,
        "jobs1_s": jobs1,
        "jobs2_s": jobs2,
        "speedup": jobs1 / jobs2,
        "jobs1_all_s": one,
        "jobs2_all_s": two,
    }


def ray_overhead() -> dict[str, float] | None:
    try:
        import ray
    except ImportError:
        return None
    spec = build_spec(SCENARIOS, "0-9", duration=0.2)
    print("Ray overhead", file=sys.stderr)
    local = _timed(spec, 2)
    with_start = _timed(spec, 2, "ray")
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        _timed(spec, 2, "ray")  # the workers' first import of MuJoCo
        warm = _timed(spec, 2, "ray")
    finally:
        ray.shutdown()
    return {
        "runs": 30,
        "local_s": local,
        "ray_with_start_s": with_start,
        "ray_warm_s": warm,
        "with_start": (with_start - local) / 30,
        "warm": (warm - local) / 30,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    args = parser.parse_args()
    load_start = os.getloadavg()
    capacity = {"start": parallel_capacity()}
    figures: dict[str, Any] = {
        "parallel_capacity": capacity,
        "speedup": speedup(1.0 if args.quick else 5.0, 1 if args.quick else 3),
        "ray_overhead_per_run_s": ray_overhead(),
        "machine": {
            "cpu_count": os.cpu_count(),
            "platform": platform.platform(),
            "python": platform.python_version(),
            "loadavg_start": load_start,
            "loadavg_end": os.getloadavg(),
            "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
        },
    }
    capacity["end"] = parallel_capacity()
    print(json.dumps(figures, indent=2))


if __name__ == "__main__":  # the spawned workers import this file: run only as a script
    main()
