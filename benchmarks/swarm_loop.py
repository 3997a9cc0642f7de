"""The full control loop at swarm scale, stage by stage (issue 11, item 7).

    python benchmarks/swarm_loop.py                       # every size, one subprocess each
    python benchmarks/swarm_loop.py --only 300 --ticks 5  # one size, in this process
    python benchmarks/swarm_loop.py --set 'safety.coupling="split"'  # every size, split safety

Prints ONE JSON object on stdout (progress on stderr). For each configuration, consensus with
mink (``paper-static-consensus`` for 12 x 10^4, ``scenarios/swarm-{100,300,1000}.toml`` for
100 x 10^5, 300 x 3.10^5 and 1000 x 10^6), the time per control tick of each stage of
:class:`~masnet_mj.simulation.Simulation`'s tick, timed from outside by calling the same parts in
the same order as ``Simulation._decide`` and ``Simulation._act``:

- ``sense``: the robots' positions and velocities from MuJoCo (and the readings when the
  sources move; the shipped swarms' sources are static, read once before the run);
- ``partition``: ``PartitionTracker.update``;
- ``policy``: ``policy.decide`` (consensus: CVT targets, the workload step, Voronoi neighbours);
- ``safety``: ``safety.filter`` (the mink layer, grouped above 50 robots, or split);
- ``observe``: the tick's metrics (H1, H2, centroid distance, closest pair);
- ``pd``: ``control.pd_force``;
- ``physics``: ``World.step`` (control.substeps physics steps, contacts counted);
- ``sources``: the sources' motion (none for static sources).

``build_s`` is the scenario's set-up (``Simulation(scenario)``: world build, sensors, policy,
safety layer), ``warmup_ticks`` ticks run first and are not counted, then ``ticks`` ticks are
timed; medians and 90th percentiles per stage, and ``total`` per tick. ``peak_rss_mib`` is the
process's peak resident memory (``resource.getrusage``): each configuration runs in its own
subprocess so that the figure is its own. The robots start packed in their corner box, so the
first ticks are the safety layer's hardest (every robot within reach of several others):
``packed`` is that start, ``spread`` the same scenario with the robots started uniformly over
the whole arena (``robots.start_box`` = the arena), the regime of most of a run.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))  # the checkout's package first, whatever is installed

from masnet_mj import control, metrics  # noqa: E402
from masnet_mj.policies import Observation  # noqa: E402
from masnet_mj.scenario import Scenario, load_scenario  # noqa: E402
from masnet_mj.simulation import Simulation  # noqa: E402

#: label -> (scenario file, ticks timed by default, starts measured by default).
CONFIGS = {
    "12x1e4": (ROOT / "scenarios" / "paper-static-consensus.toml", 50, ("packed", "spread")),
    "100x1e5": (ROOT / "scenarios" / "swarm-100.toml", 20, ("packed", "spread")),
    "300x3e5": (ROOT / "scenarios" / "swarm-300.toml", 10, ("packed", "spread")),
    "1000x1e6": (ROOT / "scenarios" / "swarm-1000.toml", 10, ("packed", "spread")),
}
STAGES = ("sense", "partition", "policy", "safety", "observe", "pd", "physics", "sources")


def log(message: str) -> None:
    print(message, file=sys.stderr, flush=True)


class Stopwatch:
    """Splits of one tick, in the order the stages run [ms]."""

    def __init__(self) -> None:
        self.splits: dict[str, float] = {}
        self.last = time.perf_counter()

    def split(self, stage: str) -> None:
        now = time.perf_counter()
        self.splits[stage] = (now - self.last) * 1e3
        self.last = now


def one_tick(sim: Simulation, episode: Any, s: Scenario) -> dict[str, float]:
    """One control tick through the simulation's own parts, timed stage by stage [ms]."""
    world, tracker, watch = sim.world, episode.tracker, Stopwatch()
    positions, velocities = world.positions(), world.velocities()
    sources = episode.sources.positions.copy()
    if episode.static_readings is not None:
        readings = episode.static_readings
        watch.split("sense")
        part = tracker.update(positions)
    else:
        readings = sim.field_model.read(sources, episode.noise_rng)
        watch.split("sense")
        part = tracker.update(positions, readings)
    watch.split("partition")
    decision = sim.policy.decide(
        Observation(positions, velocities, part, sources, readings, ridges=episode.ridges),
        episode.policy_rng,
    )
    watch.split("policy")
    targets = decision.targets
    reference = sim.safety.filter(positions, velocities, targets.positions, targets.gains)
    watch.split("safety")
    tracker.information_uncertainty(positions)
    metrics.workload_imbalance(part.masses)
    metrics.mean_centroid_distance(positions, part.centroids)
    metrics.min_pair_distance(positions)
    watch.split("observe")
    force = control.pd_force(
        positions, velocities, reference.positions, reference.velocities,
        s.control.kp * targets.gains, s.control.kd, world.masses, world.force_limit,
    )  # fmt: skip
    watch.split("pd")
    world.step(force, s.control.substeps)
    watch.split("physics")
    if not sim._sources_static():
        episode.sources.step(1.0 / s.control.rate, world.positions())
        world.set_sources(episode.sources.positions)
    watch.split("sources")
    return watch.splits


def bench_config(
    label: str, ticks: int, warmup: int, spread: bool, overrides: tuple[str, ...] = ()
) -> dict:
    """Build the configuration's simulation, warm up, and time ``ticks`` ticks by stage.

    ``spread``: the robots start uniformly over the whole arena instead of their corner box.
    ``overrides``: ``--set`` overrides of every configuration's scenario (``SECTION.KEY=VALUE``).
    """
    path = CONFIGS[label][0]
    scenario = load_scenario(path, list(overrides))
    if spread:
        size = scenario.arena_size
        start = f"robots.start_box=[[0, 0], [{size}, {size}]]"
        scenario = load_scenario(path, [*overrides, start])
    started = time.perf_counter()
    sim = Simulation(scenario)
    build = time.perf_counter() - started
    log(f"{label}: built in {build:.1f} s")
    episode = sim._start()
    rows = []
    for tick in range(warmup + ticks):
        splits = one_tick(sim, episode, scenario)
        if tick >= warmup:
            rows.append(splits)
    totals = [sum(r.values()) for r in rows]
    stages = {
        stage: {
            "median": statistics.median(r[stage] for r in rows),
            "p90": float(np.percentile([r[stage] for r in rows], 90)),
        }
        for stage in STAGES
    }
    return {
        "scenario": path.name,
        "overrides": list(overrides),
        "start": "spread" if spread else "packed",
        "robots": scenario.robots.count,
        "sensors": len(sim.sensors),
        "build_s": build,
        "warmup_ticks": warmup,
        "ticks": ticks,
        "total_ms": {"median": statistics.median(totals), "p90": float(np.percentile(totals, 90))},
        "stages_ms": stages,
        "contacts": int(sim.world.contact_count),
    }


def bench_starts(
    label: str, ticks: int, warmup: int, starts: tuple[str, ...], overrides: tuple[str, ...] = ()
) -> dict:
    """Each of ``starts`` ("packed" as shipped, "spread"), and the process's peak memory."""
    report: dict = {
        start: bench_config(label, ticks, warmup, start == "spread", overrides) for start in starts
    }
    report["peak_rss_mib"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    return report


def in_subprocess(
    label: str, ticks: int, warmup: int, starts: tuple[str, ...], overrides: tuple[str, ...] = ()
) -> dict:
    """:func:`bench_starts` in a fresh interpreter, so its peak memory is its own."""
    command = [sys.executable, __file__, "--only", label, "--ticks", str(ticks)]
    command += ["--warmup", str(warmup), "--starts", ",".join(starts)]
    command += [f"--set={override}" for override in overrides]
    done = subprocess.run(command, capture_output=True, text=True, check=True)
    sys.stderr.write(done.stderr)
    return json.loads(done.stdout)[label]


def run_all(
    ticks: int | None = None,
    warmup: int = 3,
    starts: tuple[str, ...] | None = None,
    overrides: tuple[str, ...] = (),
) -> dict:
    """Every configuration, each in its own subprocess, with the load average around them."""
    report: dict[str, Any] = {"loadavg_start": list(os.getloadavg())}
    for label, (_, default, default_starts) in CONFIGS.items():
        report[label] = in_subprocess(
            label, ticks or default, warmup, starts or default_starts, overrides
        )
    report["loadavg_end"] = list(os.getloadavg())
    return report


def goals(report: dict) -> dict[str, bool | None]:
    """Issue 11's goals that these figures decide, on the spread start and on the packed one
    (``..._packed``; None: not measured)."""
    out: dict[str, bool | None] = {}
    for start, suffix in (("spread", ""), ("packed", "_packed")):

        def figure(label: str, stage: str | None = None, start: str = start) -> float | None:
            measured = report.get(label, {}).get(start)
            if not measured:
                return None
            return (measured["stages_ms"][stage] if stage else measured["total_ms"])["median"]

        big, small = figure("1000x1e6"), figure("100x1e5")
        guard = figure("1000x1e6", "safety")
        out[f"full_tick_1000x1e6_le_100ms{suffix}"] = None if big is None else big <= 100.0
        out[f"full_tick_100x1e5_le_5ms{suffix}"] = None if small is None else small <= 5.0
        out[f"growth_1000_over_100_le_20{suffix}"] = (
            None if big is None or not small else big / small <= 20
        )
        out[f"safety_1000_le_15ms{suffix}"] = None if guard is None else guard <= 15.0
    peak = report.get("1000x1e6", {}).get("peak_rss_mib")
    out["peak_memory_1000x1e6_le_2GiB"] = None if peak is None else peak <= 2048
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--only", choices=sorted(CONFIGS), help="one configuration, in-process")
    parser.add_argument("--ticks", type=int, help="ticks timed (default per configuration)")
    parser.add_argument("--warmup", type=int, default=3, help="ticks run before timing")
    parser.add_argument("--starts", help="comma-separated: packed, spread (default per size)")
    parser.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="SECTION.KEY=VALUE",
        help="override every configuration's scenario, e.g. --set safety.coupling='\"split\"'",
    )
    args = parser.parse_args(argv)
    chosen = tuple(args.starts.split(",")) if args.starts else None
    overrides = tuple(args.set)
    if args.only:
        _, default, starts = CONFIGS[args.only]
        ticks = args.ticks or default
        report: dict[str, Any] = {
            args.only: bench_starts(args.only, ticks, args.warmup, chosen or starts, overrides)
        }
    else:
        report = run_all(args.ticks, args.warmup, chosen, overrides)
        report["goals"] = goals(report)
    print(json.dumps(report, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
