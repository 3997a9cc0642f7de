"""``masnet-mj run``: one scenario headless, optionally recorded for the Rerun viewer."""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from masnet_mj.cli import video as video_cli
from masnet_mj.cli.common import (
    EXIT_BAD_INPUT,
    add_scenario_options,
    exit_status,
    given_overrides,
    load,
)
from masnet_mj.exceptions import MasnetError
from masnet_mj.scenario import resolve_scenario


def add_parser(sub: Any) -> None:
    """The ``run`` subcommand and its options."""
    run = sub.add_parser("run", help="run one scenario headless")
    run.add_argument("scenario", help="scenario TOML file, or a shipped scenario's name")
    run.add_argument("--out", type=Path, help="output folder (default: out/<scenario name>)")
    run.add_argument(
        "--replace",
        action="store_true",
        help="replace an earlier run of another scenario in --out (default: keep it, and "
        "write this run to OUT-2, OUT-3, ...)",
    )
    add_scenario_options(run)
    video_cli.add_video_options(run.add_argument_group("video"))
    recording = run.add_argument_group("recording (Rerun)")
    recording.add_argument("--rrd", type=Path, metavar="FILE", help="save a Rerun recording")
    recording.add_argument(
        "--spawn", action="store_true", help="stream the run to a live Rerun viewer"
    )
    recording.add_argument(
        "--rrd-hz",
        type=float,
        default=None,
        metavar="HZ",
        help="logging rate [Hz of simulated time] (default 20), independent of the control rate",
    )
    recording.add_argument(
        "--render",
        action="store_true",
        help="also log top-down MuJoCo frames, rendered offscreen (MUJOCO_GL=egl or osmesa)",
    )


def main(args: argparse.Namespace) -> int:
    """Run the command; returns the exit status."""
    scenario = load(resolve_scenario(args.scenario), args)
    out_dir = args.out if args.out is not None else Path("out") / scenario.name
    recording = _check_recording_options(args)
    video_cli.check_video_options(args)
    # Imported after the recording and video options: --render and --video must choose
    # MuJoCo's GL backend before MuJoCo is first imported (by the simulation).
    from masnet_mj.output import check_distinct, check_rerun, claim_folder, probe_folder, provenance
    from masnet_mj.simulation import Simulation

    check_distinct(Path(scenario.path), out_dir, args.rrd, args.video)
    if args.replace:  # only a replacement rewrites the folder's scenario.toml
        check_rerun(scenario, out_dir)
    probe_folder(out_dir, "--out")
    # The lock: a second writer is refused before any run time is spent. An earlier run of
    # another scenario in out_dir is kept, and this run goes to out_dir-2, -3, ...
    claim = claim_folder(out_dir, scenario, provenance(given_overrides(args)), replace=args.replace)
    folder = claim.folder
    try:
        if folder.path != out_dir:
            check_distinct(Path(scenario.path), folder.path, args.rrd, args.video)
        sim = Simulation(scenario)
        video = video_cli.make_video_writer(args, sim)
        folder.begin(sim.info)
        return _run(sim, folder, video, args, recording, claim.kept_line())
    finally:
        folder.release()  # after a failure or a stop before the run: the old files stay


def _run(
    sim: Any,
    folder: Any,
    video: Any,
    args: argparse.Namespace,
    recording: bool,
    kept: str | None = None,
) -> int:
    """Run, then close the recorder and the video and write the folder, signals held."""
    from masnet_mj import stopping
    from masnet_mj.output import ran

    observers: list[Any] = [folder] if video is None else [folder, video]
    closers: list[Any] = [] if video is None else [video.close]
    result = None
    summary: dict[str, Any] = {}
    failures: list[str] = []
    try:
        if not recording:
            # Recording off: the rerun module is never imported and no recorder runs.
            result = sim.run(observers=observers, progress=True, spill=folder.spill)
        else:
            result = _run_recorded(sim, args, observers, closers)
    finally:
        # Also after Ctrl-C (run() returns normally, marked interrupted) or an error: the
        # recording gets its footer, the video its trailer, and a second signal waits.
        with stopping.deferred() as held:
            failures = [failure for close in closers if (failure := close()) is not None]
            if result is not None and ran(result):
                try:
                    summary = folder.finish(result)
                except MasnetError as exc:  # a full disk, a folder removed under us
                    summary, failures = result.summary(), [str(exc), *failures]
    if not ran(result):
        # Stopped as it started: the folder keeps its previous run.
        print(f"masnet-mj: interrupted before the first tick; {folder.path} kept", file=sys.stderr)
        return exit_status(result, held)
    return _finish(result, summary, folder, args, failures, held, kept)


def _finish(
    result: Any,
    summary: dict[str, Any],
    folder: Any,
    args: argparse.Namespace,
    failures: list[str],
    held: list[int],
    kept: str | None = None,
) -> int:
    """Print the run's summary and what went wrong; choose the exit status."""
    _print_summary(summary, folder.path, folder.failure is None, folder.written, folder.kept)
    if kept is not None:
        print(f"  {kept}")
    if folder.replaced is not None:
        print(f"  replaced the earlier run in {folder.path}, {folder.replaced.describe()}")
    if not failures and args.rrd is not None:
        print(f"  wrote {args.rrd} (open it with: masnet-mj view {args.rrd})")
    if not failures and args.video is not None:
        print(f"  wrote {args.video}")
    if result.status == "diverged":
        print(f"masnet-mj: diverged: {result.stop_reason}", file=sys.stderr)
    for failure in failures:
        print(f"masnet-mj: {failure}", file=sys.stderr)
        return EXIT_BAD_INPUT
    return exit_status(result, held)


def _check_recording_options(args: argparse.Namespace) -> bool:
    """Validate the recording flags before the run; True if the run is recorded."""
    if args.render and (args.rrd is not None or args.spawn):
        # First: masnet_mj.output imports the simulation, and so MuJoCo.
        video_cli.prepare_headless_gl()
    from masnet_mj import versions
    from masnet_mj.exceptions import OutputError
    from masnet_mj.output import probe_file

    recording = args.rrd is not None or args.spawn
    if not recording:
        for flag, given in (("--rrd-hz", args.rrd_hz is not None), ("--render", args.render)):
            if given:
                raise OutputError(f"{flag}: needs --rrd FILE or --spawn")
        return False
    if args.rrd_hz is not None and not (args.rrd_hz > 0 and args.rrd_hz < float("inf")):
        raise OutputError(f"--rrd-hz: must be a positive number of Hz, got {args.rrd_hz}")
    # Rerun's own log lines (its file writer's errors) would reach the terminal raw: the run
    # reports a failed recording in one line of its own. RUST_LOG=warn shows them again.
    os.environ.setdefault("RUST_LOG", "off")
    # Before anything is written, and before the rerun module is imported: a release outside
    # the tested range may not even import.
    versions.check_supported("rerun-sdk", "--rrd" if args.rrd is not None else "--spawn")
    if args.rrd is not None:
        probe_file(args.rrd, "--rrd")
    if args.spawn and sys.platform.startswith("linux"):
        if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
            raise OutputError(
                "--spawn: no display for a live viewer; record with --rrd FILE and open it "
                "with masnet-mj view FILE where there is one"
            )
    return True


def _run_recorded(
    sim: Any, args: argparse.Namespace, observers: list[Any], closers: list[Any]
) -> Any:
    """Run with a recorder, whose close (and the camera's) join ``closers``; the result."""
    from masnet_mj import recording

    camera = None
    if args.render:
        from masnet_mj.camera import RenderUnavailable, TopDownCamera

        try:
            camera = TopDownCamera(sim.world)
        except RenderUnavailable as exc:
            print(f"masnet-mj: --render: {exc}; recording without frames", file=sys.stderr)
    if camera is not None:
        closers.append(lambda: camera.close())
    # Recorded beside its name and renamed into place once complete: a failed or killed
    # recording never stands in for a previous one at the name given.
    partial = None if args.rrd is None else args.rrd.with_name(f".{args.rrd.name}.partial")
    stream = recording.open_stream(
        rrd=partial,
        spawn=args.spawn,
        name=sim.scenario.name,
        layout=recording.blueprint(camera=camera is not None, arena_size=sim.info.arena_size),
    )
    # First: the recording is finished before the camera it reads goes. Registered as soon as
    # the stream exists: a stop while the recorder logs the run's static data (a few hundred
    # ms) must not leave the partial file behind.
    made: list[Any] = []
    closers.insert(0, lambda: _close_recording(made, stream, partial, args.rrd))
    made.append(
        recording.Recorder(
            sim.info,
            stream,
            hz=args.rrd_hz if args.rrd_hz is not None else recording.DEFAULT_HZ,
            scenario_text=recording.scenario_document(sim.scenario.path, given_overrides(args)),
            frames=camera.render if camera is not None else None,
        )
    )
    return sim.run(observers=[*observers, made[0]], progress=True, spill=observers[0].spill)


def _close_recording(
    made: list[Any], stream: Any, partial: Path | None, rrd: Path | None
) -> str | None:
    """Close the recorder (``made``: it, or nothing if the stop came while it was being made)
    and move the recording into place; None, or why it failed (one line)."""
    from masnet_mj.output import disk_full, write_error

    if not made:  # stopped before the recorder existed: no recording, nothing left of it
        stream.disconnect()
        if partial is not None:
            partial.unlink(missing_ok=True)
        return None
    failure = made[0].close()
    if partial is None or rrd is None:
        return failure
    if failure is None:
        try:
            os.replace(partial, rrd)
        except OSError as exc:
            failure = write_error(exc, f"--rrd {rrd}")
    if failure is not None:
        if disk_full(rrd.parent):  # Rerun's writer thread only says that it stopped
            failure = f"--rrd {rrd}: cannot be written (No space left on device)"
        else:
            failure = f"--rrd {rrd}: {failure}"
        partial.unlink(missing_ok=True)
    return failure


def _print_summary(
    summary: dict[str, Any],
    out_dir: Path,
    written: bool = True,
    files: Sequence[str] = (),
    kept_files: Sequence[str] = (),
) -> None:
    state = {"complete": "ran", "interrupted": "INTERRUPTED at", "diverged": "DIVERGED at"}[
        summary["status"]
    ]
    print(
        f"{summary['scenario']}: {state} {summary['sim_time_s']:.2f} s simulated in "
        f"{summary['wall_time_s']:.2f} s ({summary['algorithm']}, {summary['n_robots']} robots, "
        f"{summary['n_sensors']} sensors, seed {summary['seed']})"
    )
    print(
        f"  H1 final {summary['h1_final']:.6f}  tail mean {summary['h1_tail_mean']:.6f}\n"
        f"  H2 final {summary['h2_final']:.3e}  tail mean {summary['h2_tail_mean']:.3e}\n"
        f"  mean distance to centroid {summary['mean_centroid_distance_final']:.5f} m"
    )
    print(
        f"  robot-robot contacts {summary['robot_contacts']}, smallest centre distance "
        f"{summary['min_pair_distance']:.4f} m (safety: {summary['safety']}, "
        f"{summary['safety_failures']} failed solves)"
    )
    if "gas_initial" in summary:  # the neutralization model's job
        clean = summary.get("time_to_clean")
        print(
            f"  gas {summary['gas_initial']:.4g} -> {summary['gas_final']:.4g}, "
            + (f"clean after {clean:.2f} s" if clean is not None else "not clean by the end")
            + f", neutralizer used {summary.get('neutralizer_used_total', 0.0):.4g}"
        )
    for warning in summary["mujoco_warnings"]:
        print(f"  MuJoCo warning: {warning}")
    if written:
        kept = "".join(f" (kept its {name})" for name in kept_files)
        print(f"  wrote {out_dir}/: {', '.join(files)}{kept}")
