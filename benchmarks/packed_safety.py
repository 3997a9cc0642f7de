"""The grouped safety layer on the packed start of the shipped swarms, recorded and replayed.

``record`` runs a swarm scenario (``scenarios/swarm-{100,300,1000}.toml``, robots packed in their
corner box as shipped, or ``--spread`` over the whole arena) through the simulation's own parts
for ``--ticks`` control ticks and saves every safety call's inputs (positions, targets, gains)
and answer (velocities) to an ``.npz``. ``replay`` feeds those inputs, in order, to a freshly
built layer of the same scenario (so its warm start sees the same sequence) and reports the
time per tick and the largest velocity difference from the recorded answers::

    python benchmarks/packed_safety.py record swarm-1000 --ticks 60 --out /tmp/packed-1000.npz
    python benchmarks/packed_safety.py replay swarm-1000 /tmp/packed-1000.npz

``--layers k`` replays k copies of the layer side by side, tick by tick (their spread is the
noise of the shared machine). To compare two versions of the code, replay the same recording
from each checkout, alternately.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))  # the checkout's package first, whatever is installed

from benchmarks.swarm_loop import one_tick  # noqa: E402
from masnet_mj.safety import MinkSafety  # noqa: E402
from masnet_mj.scenario import Scenario, load_scenario  # noqa: E402
from masnet_mj.simulation import Simulation  # noqa: E402


def scenario_of(name: str, spread: bool) -> Scenario:
    """The shipped scenario ``name``, its robots started over the whole arena if ``spread``."""
    path = ROOT / "scenarios" / f"{name}.toml"
    scenario = load_scenario(path)
    if spread:
        size = scenario.arena_size
        scenario = load_scenario(path, [f"robots.start_box=[[0, 0], [{size}, {size}]]"])
    return scenario


def record(name: str, ticks: int, spread: bool, out: Path) -> None:
    """Run ``ticks`` ticks and save the safety layer's inputs and answers."""
    scenario = scenario_of(name, spread)
    started = time.perf_counter()
    sim = Simulation(scenario)
    print(f"built in {time.perf_counter() - started:.1f} s", file=sys.stderr)
    layer, calls = sim.safety, []
    shipped = layer.filter

    def recording(positions, velocities, targets, gains):  # type: ignore[no-untyped-def]
        reference = shipped(positions, velocities, targets, gains)
        calls.append((positions.copy(), targets.copy(), gains.copy(), reference))
        return reference

    layer.filter = recording  # type: ignore[method-assign]
    episode = sim._start()
    for tick in range(ticks):
        one_tick(sim, episode, scenario)
        print(f"tick {tick}: safety {calls[-1][3].solve_ms:.1f} ms", file=sys.stderr)
    np.savez_compressed(
        out,
        positions=np.array([c[0] for c in calls]),
        targets=np.array([c[1] for c in calls]),
        gains=np.array([c[2] for c in calls]),
        velocities=np.array([c[3].velocities for c in calls]),
        failed=np.array([c[3].failed for c in calls]),
        solve_ms=np.array([c[3].solve_ms for c in calls]),
        contacts=np.array(sim.world.contact_count),
    )


def replay(name: str, recording: Path, spread: bool, copies: int) -> dict:
    """Time per tick and largest answer difference of each layer on the recorded inputs."""
    data = np.load(recording)
    scenario = scenario_of(name, spread)
    variants = [f"layer {i}" for i in range(copies)]
    layers: dict[str, MinkSafety] = {}
    build: dict[str, float] = {}
    for variant in variants:
        started = time.perf_counter()
        layer = Simulation(scenario).safety
        build[variant] = time.perf_counter() - started
        assert isinstance(layer, MinkSafety)
        layers[variant] = layer
    times: dict[str, list[float]] = {v: [] for v in variants}
    worst: dict[str, list[float]] = {v: [] for v in variants}
    zeros = np.zeros_like(data["positions"][0])
    for tick in range(len(data["positions"])):
        for variant, layer in layers.items():
            p, t, g = data["positions"][tick], data["targets"][tick], data["gains"][tick]
            reference = layer.filter(p, zeros, t, g)
            times[variant].append(reference.solve_ms)
            worst[variant].append(
                float(np.abs(reference.velocities - data["velocities"][tick]).max())
            )
    recorded = data["solve_ms"]
    return {
        "recording": str(recording),
        "ticks": len(recorded),
        "load_average": list(os.getloadavg()),
        "recorded_ms": _summary(recorded),
        "variants": {
            v: {
                "build_s": build[v],
                "ms": _summary(np.array(times[v])),
                "ms_ticks_3_10": _summary(np.array(times[v][2:10])),
                "max_velocity_difference": max(worst[v]),
                "largest_group": layers[v].largest_group,
                "group_qps": layers[v].group_solves,
            }
            for v in variants
        },
    }


def _summary(ms: np.ndarray) -> dict[str, float]:
    return {
        "median": float(np.median(ms)),
        "p90": float(np.percentile(ms, 90)),
        "mean": float(ms.mean()),
        "max": float(ms.max()),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("command", choices=["record", "replay"])
    parser.add_argument("scenario", help="swarm-300 or swarm-1000")
    parser.add_argument("recording", nargs="?", type=Path, help="the .npz to replay")
    parser.add_argument("--ticks", type=int, default=60)
    parser.add_argument("--spread", action="store_true", help="robots over the whole arena")
    parser.add_argument("--out", type=Path, default=Path("/tmp/packed-safety.npz"))
    parser.add_argument("--layers", type=int, default=1, help="copies replayed side by side")
    args = parser.parse_args()
    if args.command == "record":
        record(args.scenario, args.ticks, args.spread, args.out)
    else:
        print(json.dumps(replay(args.scenario, args.recording, args.spread, args.layers), indent=2))


if __name__ == "__main__":
    main()
