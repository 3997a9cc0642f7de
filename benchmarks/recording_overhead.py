"""Recording overhead: a recorded run against an unrecorded one, side by side in one process.

Runs ``paper-dynamic-consensus`` (or another scenario) alternately without and with a Rerun
recording at the default logging rate, a few times each, and prints one JSON document with
the median wall times of the loop, their ratio (the target is at most 1.2), the ratio of
process CPU times (Rerun encodes and writes on its own threads), the wall time spent inside the
recorder's calls during the recorded runs, the size of the ``.rrd`` and the load average before
and after (the machine may be shared). The recorded timing includes closing the recording
(flushing it to disk).

It also replays the ticks of one unrecorded run into a recorder, without the simulation, and
reports the recorder's cost per logged frame (process CPU time, so Rerun's threads included,
and the closing flush): a figure that the noise of a shared machine disturbs far less than
the ratio of two whole runs.

    python benchmarks/recording_overhead.py [--duration S] [--repeats N] [--hz HZ]

Without ``--duration`` the scenario's own duration (60 s simulated) is used.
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

from masnet_mj import recording
from masnet_mj.scenario import Scenario, load_scenario
from masnet_mj.simulation import Simulation
from masnet_mj.tick import TickState

ROOT = Path(__file__).resolve().parent.parent


def timed_run(scenario: Scenario, rrd: Path | None, hz: float) -> tuple[float, float, float]:
    """Wall and CPU time [s] of one run (world built beforehand), recording to rrd if given,
    and the wall time [s] spent inside the recorder's calls and its closing (0 unrecorded).

    CPU time is the whole process's, so it includes Rerun's encoding and writing threads.
    """
    sim = Simulation(scenario)
    if rrd is None:
        wall, cpu = time.perf_counter(), time.process_time()
        sim.run()
        return time.perf_counter() - wall, time.process_time() - cpu, 0.0
    stream = recording.open_stream(
        rrd=rrd, name=scenario.name, layout=recording.blueprint(arena_size=sim.info.arena_size)
    )
    recorder = recording.Recorder(sim.info, stream, hz=hz)
    inside = 0.0

    def observe(state: TickState) -> None:
        nonlocal inside
        start = time.perf_counter()
        recorder(state)
        inside += time.perf_counter() - start

    wall, cpu = time.perf_counter(), time.process_time()
    sim.run(observers=[observe])
    closing = time.perf_counter()
    failure = recorder.close()
    inside += time.perf_counter() - closing
    if failure is not None:
        raise SystemExit(failure)
    return time.perf_counter() - wall, time.process_time() - cpu, inside


class _CountingRecorder(recording.Recorder):
    """A recorder that counts the frames it logs."""

    logged = 0

    def log_tick(self, state: TickState) -> None:
        self.logged += 1
        super().log_tick(state)


def recorder_cost(scenario: Scenario, rrd: Path, hz: float, repeats: int) -> tuple[float, int]:
    """Median process CPU time [s] per logged frame of a recorder fed one run's ticks, and the
    number of frames."""
    sim = Simulation(scenario)
    states: list[TickState] = []
    sim.run(observers=[states.append])
    costs, frames = [], 0
    for _ in range(repeats):
        stream = recording.open_stream(
            rrd=rrd, name=scenario.name, layout=recording.blueprint(arena_size=sim.info.arena_size)
        )
        recorder = _CountingRecorder(sim.info, stream, hz=hz)
        cpu = time.process_time()
        for state in states:
            recorder(state)
        recorder.close()
        frames = recorder.logged
        costs.append((time.process_time() - cpu) / frames)
    return statistics.median(costs), frames


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--scenario", type=Path, default=ROOT / "scenarios" / "paper-dynamic-consensus.toml"
    )
    parser.add_argument("--duration", type=float, help="simulated seconds (default: scenario's)")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--hz", type=float, default=recording.DEFAULT_HZ, help="logging rate")
    args = parser.parse_args(argv)

    scenario = load_scenario(args.scenario, duration=args.duration)
    load_before = os.getloadavg()
    plain, recorded = [], []
    with tempfile.TemporaryDirectory() as tmp:
        rrd = Path(tmp) / "run.rrd"
        # Alternate the two, so that a slow spell of a shared machine hits both alike.
        for _ in range(args.repeats):
            plain.append(timed_run(scenario, None, args.hz))
            recorded.append(timed_run(scenario, rrd, args.hz))
        size = rrd.stat().st_size
        per_frame, frames = recorder_cost(scenario, rrd, args.hz, args.repeats)
    load_after = os.getloadavg()
    median_plain = statistics.median(w for w, _, _ in plain)
    median_recorded = statistics.median(w for w, _, _ in recorded)
    cpu_plain = statistics.median(c for _, c, _ in plain)
    cpu_recorded = statistics.median(c for _, c, _ in recorded)
    report = {
        "scenario": scenario.name,
        "sim_time_s": scenario.duration,
        "rrd_hz": args.hz,
        "repeats": args.repeats,
        "wall_s_unrecorded": [round(w, 3) for w, _, _ in plain],
        "wall_s_recorded": [round(w, 3) for w, _, _ in recorded],
        "median_s_unrecorded": round(median_plain, 3),
        "median_s_recorded": round(median_recorded, 3),
        "ratio": round(median_recorded / median_plain, 3),
        # Each recorded run against the unrecorded run just before it: a slow spell of a
        # shared machine hits both of a pair alike.
        "median_pairwise_ratio": round(
            statistics.median(r[0] / u[0] for u, r in zip(plain, recorded, strict=True)), 3
        ),
        "target_ratio": 1.2,
        "cpu_ratio": round(cpu_recorded / cpu_plain, 3),
        "median_s_inside_recorder": round(statistics.median(i for _, _, i in recorded), 3),
        "rrd_bytes": size,
        "rrd_mib": round(size / 2**20, 2),
        "recorder_ms_per_frame": round(per_frame * 1e3, 3),
        "frames": frames,
        "machine": f"{platform.machine()}, {os.cpu_count()} cores, Python {sys.version.split()[0]}",
        "load_average_1_5_15_min_before": [round(x, 2) for x in load_before],
        "load_average_1_5_15_min_after": [round(x, 2) for x in load_after],
    }
    print(json.dumps(report, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
