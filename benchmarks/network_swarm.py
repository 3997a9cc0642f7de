"""The network's cost at swarm scale (issue 26, item 5): ``swarm-1000`` over a lossy network
against the perfect one, per control tick.

    python benchmarks/network_swarm.py                  # 30 ticks per setting, spread start
    python benchmarks/network_swarm.py --ticks 10 --start packed
    python benchmarks/network_swarm.py --scenario scenarios/paper-static-consensus.toml --ticks 200

Prints ONE JSON object on stdout (progress on stderr): per setting the median and 90th
percentile of the wall time of one :meth:`~masnet_mj.simulation.Simulation.step` (act, then
measure and decide the next tick: the whole loop), the network's own share of it
(``NetworkModel.observe``: both channels, and the tick's Voronoi links, which the consensus
policy then reads instead of building its own diagram) and each lossy setting's median over
the perfect one's (``ratio_to_perfect``, the goal's figure).

The settings run side by side, a few ticks of each in turn, so that the load of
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
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))  # the checkout's package first, whatever is installed

from masnet_mj.network import NetworkModel  # noqa: E402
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


#: Wall time of each NetworkModel.observe call [ms], read after each step.
OBSERVED: list[float] = []


def _timed_observe() -> None:
    """Time the network's own share of a tick (both channels), apart from the rest."""
    observe = NetworkModel.observe

    def timed(self: NetworkModel, *args: Any, **kwargs: Any) -> Any:
        started = time.perf_counter()
        result = observe(self, *args, **kwargs)
        OBSERVED.append((time.perf_counter() - started) * 1e3)
        return result

    NetworkModel.observe = timed  # type: ignore[method-assign]


def log(message: str) -> None:
    print(message, file=sys.stderr, flush=True)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ticks", type=int, default=30, help="ticks timed per setting")
    parser.add_argument("--warmup", type=int, default=3)
    parser.add_argument("--block", type=int, default=5, help="ticks of a setting in a row")
    parser.add_argument("--start", choices=("spread", "packed"), default="spread")
    parser.add_argument("--scenario", type=Path, default=SCENARIO, help="another scenario file")
    args = parser.parse_args()
    scenario = args.scenario
    base: list[str] = []
    if args.start == "spread":
        size = load_scenario(scenario).arena_size
        base = [f"robots.start_box=[[0, 0], [{size}, {size}]]"]
    out: dict[str, object] = {
        "scenario": scenario.name,
        "start": args.start,
        "loadavg_start": os.getloadavg(),
        "python": platform.python_version(),
        "machine": platform.machine(),
        "cpus": os.cpu_count(),
    }
    _timed_observe()
    sims: dict[str, Simulation] = {}
    for name, items in SETTINGS.items():
        log(f"building {name}")
        started = time.perf_counter()
        sims[name] = sim = Simulation(load_scenario(scenario, [*base, *items]))
        sim.reset()
        for _ in range(args.warmup):
            sim.step()
        log(f"  {time.perf_counter() - started:.1f} s with {args.warmup} warm-up ticks")
    times: dict[str, list[float]] = {name: [] for name in SETTINGS}
    network: dict[str, list[float]] = {name: [] for name in SETTINGS}
    while min(len(t) for t in times.values()) < args.ticks:
        for name, sim in sims.items():
            for _ in range(args.block):
                OBSERVED.clear()
                started = time.perf_counter()
                sim.step()
                times[name].append((time.perf_counter() - started) * 1e3)
                network[name].append(sum(OBSERVED))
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
            # The network's own share of those ticks (NetworkModel.observe; 0: perfect).
            "network_ms": {"median": statistics.median(network[name][: args.ticks])},
        }
    out["ratio_to_perfect"] = {
        name: medians[name] / medians["perfect"] for name in SETTINGS if name != "perfect"
    }

    out["loadavg_end"] = os.getloadavg()
    print(json.dumps(out, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
