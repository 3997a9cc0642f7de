"""The network's cost at swarm scale (issue 26, item 5): ``swarm-1000`` over a lossy network
against the perfect one, per control tick.

    python benchmarks/network_swarm.py                  # 30 ticks per setting, spread start
    python benchmarks/network_swarm.py --ticks 10 --start packed

Prints ONE JSON object on stdout (progress on stderr): per setting the median and 90th
percentile of the wall time of one :meth:`~masnet_mj.simulation.Simulation.step` (act, then
measure and decide the next tick: the whole loop), and each lossy setting's median over the
perfect one's. The settings run side by side, a few ticks of each in turn, so that the load of
a shared machine falls on all alike. ``spread`` starts the robots uniformly over the arena (the
regime of most of a run; the packed corner start is the safety layer's hardest, which the
network does not touch). The goal: at most 1.5x the perfect network's time per tick.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))  # the checkout's package first, whatever is installed

from masnet_mj.scenario import load_scenario  # noqa: E402
from masnet_mj.simulation import Simulation  # noqa: E402

SCENARIO = ROOT / "scenarios" / "swarm-1000.toml"
#: Setting -> its --set items. "lossy" is scenarios/lossy-consensus.toml's network.
SETTINGS: dict[str, tuple[str, ...]] = {
    "perfect": (),
    "lossy": (
        "network.loss=0.1",
        "network.delay=0.1",
        "network.link_loss=0.1",
        "network.robot_range=0.6",
    ),
    "lossy+sensor_range": (
        "network.loss=0.1",
        "network.delay=0.1",
        "network.link_loss=0.1",
        "network.robot_range=0.6",
        "network.sensor_range=0.5",
    ),
}


def log(message: str) -> None:
    print(message, file=sys.stderr, flush=True)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ticks", type=int, default=30, help="ticks timed per setting")
    parser.add_argument("--warmup", type=int, default=3)
    parser.add_argument("--block", type=int, default=5, help="ticks of a setting in a row")
    parser.add_argument("--start", choices=("spread", "packed"), default="spread")
    args = parser.parse_args()
    base: list[str] = []
    if args.start == "spread":
        size = load_scenario(SCENARIO).arena_size
        base = [f"robots.start_box=[[0, 0], [{size}, {size}]]"]
    out: dict[str, object] = {
        "scenario": SCENARIO.name,
        "start": args.start,
        "loadavg_start": os.getloadavg(),
        "python": platform.python_version(),
        "machine": platform.machine(),
        "cpus": os.cpu_count(),
    }
    sims: dict[str, Simulation] = {}
    for name, items in SETTINGS.items():
        log(f"building {name}")
        started = time.perf_counter()
        sims[name] = sim = Simulation(load_scenario(SCENARIO, [*base, *items]))
        sim.reset()
        for _ in range(args.warmup):
            sim.step()
        log(f"  {time.perf_counter() - started:.1f} s with {args.warmup} warm-up ticks")
    times: dict[str, list[float]] = {name: [] for name in SETTINGS}
    while min(len(t) for t in times.values()) < args.ticks:
        for name, sim in sims.items():
            for _ in range(args.block):
                started = time.perf_counter()
                sim.step()
                times[name].append((time.perf_counter() - started) * 1e3)
        log(f"  {len(times['perfect'])} ticks each")
    medians = {}
    for name, values in times.items():
        values = values[: args.ticks]
        medians[name] = statistics.median(values)
        out[name] = {
            "overrides": list(SETTINGS[name]),
            "tick_ms": {
                "median": medians[name],
                "p90": statistics.quantiles(values, n=10)[-1],
            },
        }
    out["ratio_to_perfect"] = {
        name: medians[name] / medians["perfect"] for name in SETTINGS if name != "perfect"
    }
    out["loadavg_end"] = os.getloadavg()
    print(json.dumps(out, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
