"""A sweep: its folders, resuming, failing runs, determinism over --jobs, baseline ratios."""

from __future__ import annotations

import csv
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from masnet_mj.cli import main
from masnet_mj.experiments import build_spec, run_sweep

ROOT = Path(__file__).resolve().parent.parent
#: Wall-clock figures: they differ between two runs of the same sweep.
WALL_CLOCK = ("wall_time_s", "safety_solve_ms_mean")


def _table(path: Path) -> list[dict[str, str]]:
    with open(path, encoding="utf-8", newline="") as handle:
        return list(csv.DictReader(handle))


def _deterministic(path: Path) -> list[dict[str, str]]:
    return [{k: v for k, v in row.items() if k not in WALL_CLOCK} for row in _table(path)]


def _sweep(out: Path, *extra: str, seeds: str = "0-1", jobs: int = 2) -> int:
    return main(
        [
            *("sweep", "paper-static-cvt", "--seeds", seeds, "--duration", "0.2"),
            *("--out", str(out), "--jobs", str(jobs), *extra),
        ]
    )


def test_each_run_gets_its_own_folder_and_row(tmp_path: Path):
    assert _sweep(tmp_path, "--grid", "policy.algorithm=cvt,consensus") == 0
    ids = [
        f"paper-static-cvt__policy.algorithm={alg}__seed000{seed}"
        for alg in ("cvt", "consensus")
        for seed in (0, 1)
    ]
    assert sorted(p.name for p in (tmp_path / "runs").iterdir()) == sorted(ids)
    rows = _table(tmp_path / "runs.csv")
    assert [r["run_id"] for r in rows] == ids
    assert list(rows[0])[:8] == [
        "run_id",
        "scenario",
        "policy.algorithm",
        "seed",
        "status",
        "reason",
        "folder",
        "scenario_file",
    ]
    assert rows[2]["algorithm"] == "consensus" and rows[2]["folder"] == f"runs/{ids[2]}"
    assert {r["status"] for r in rows} == {"complete"}
    assert (tmp_path / "runs" / ids[0] / "summary.json").is_file()
    aggregate = _table(tmp_path / "aggregate.csv")
    h2 = [r for r in aggregate if r["metric"] == "h2_tail_mean"]
    assert [(r["policy.algorithm"], r["n"]) for r in h2] == [("cvt", "2"), ("consensus", "2")]
    assert float(h2[0]["ci_low"]) <= float(h2[0]["mean"]) <= float(h2[0]["ci_high"])


def test_a_resumed_sweep_runs_only_what_is_missing(tmp_path: Path):
    assert _sweep(tmp_path, seeds="0-1") == 0  # half the sweep, as if stopped there
    done = {p.parent.name: p.stat().st_mtime_ns for p in (tmp_path / "runs").glob("*/summary.json")}
    assert _sweep(tmp_path, seeds="0-3") == 0
    after = {
        p.parent.name: p.stat().st_mtime_ns for p in (tmp_path / "runs").glob("*/summary.json")
    }
    assert len(after) == 4
    assert all(after[name] == mtime for name, mtime in done.items())
    assert len(_table(tmp_path / "runs.csv")) == 4


def test_earlier_runs_of_other_settings_are_never_replaced_silently(tmp_path: Path, capsys):
    assert _sweep(tmp_path, seeds="0") == 0
    capsys.readouterr()
    summary = next((tmp_path / "runs").glob("*/summary.json"))
    before = {p.name: p.read_bytes() for p in tmp_path.rglob("*") if p.is_file()}
    # Another --set (or --duration) under the same run ids: refused before anything is written.
    assert _sweep(tmp_path, "--set", "control.kp=3.0", seeds="0-1") == 2
    assert capsys.readouterr().err == (
        f"masnet-mj: --out {tmp_path}: holds 1 earlier run(s) of other settings under this "
        "sweep's run ids (runs/paper-static-cvt__base__seed0000: control.kp differs); give "
        "another --out, or --replace to replace them\n"
    )
    assert {p.name: p.read_bytes() for p in tmp_path.rglob("*") if p.is_file()} == before
    # --replace replaces it, and says so.
    assert _sweep(tmp_path, "--set", "control.kp=3.0", "--replace", seeds="0-1") == 0
    out = capsys.readouterr().out
    assert "; 1 replaced earlier runs of other settings;" in out
    assert json.loads(summary.read_text())["provenance"]["overrides"][0] == "--set control.kp=3.0"
    # The same sweep again reuses both runs and says so.
    assert _sweep(tmp_path, "--set", "control.kp=3.0", seeds="0-1") == 0
    assert "sweep: 2 runs (2 complete); 2 reused (complete already);" in capsys.readouterr().out


def test_a_failing_run_is_recorded_and_the_sweep_goes_on(tmp_path: Path, capsys):
    assert _sweep(tmp_path, "--grid", "robots.count=0,4", seeds="0") == 3
    rows = _table(tmp_path / "runs.csv")
    assert [(r["robots.count"], r["status"]) for r in rows] == [("0", "failed"), ("4", "complete")]
    assert rows[0]["reason"] == "--set: robots.count: must be positive, got 0"
    assert rows[0]["folder"] == "" and rows[0]["h1_final"] == ""
    assert "paper-static-cvt__robots.count=0__seed0000: failed: --set: robots.count" in (
        capsys.readouterr().err
    )


def test_jobs_do_not_change_the_runs_table(tmp_path: Path):
    assert _sweep(tmp_path / "one", jobs=1, seeds="0-2") == 0
    assert _sweep(tmp_path / "two", jobs=2, seeds="0-2") == 0
    assert _deterministic(tmp_path / "one" / "runs.csv") == _deterministic(
        tmp_path / "two" / "runs.csv"
    )


def test_paired_ratios_divide_by_the_baseline_at_the_same_seed(tmp_path: Path):
    spec = build_spec(["paper-static-consensus"], "0-1", duration=0.2, baseline="paper-static-cvt")
    assert [label for label, _ in spec.scenarios] == ["paper-static-consensus", "paper-static-cvt"]
    outcome = run_sweep(spec, tmp_path, jobs=2)
    assert outcome.exit_status == 0
    runs = {(r["scenario"], r["seed"]): r for r in outcome.rows}
    paired = _table(tmp_path / "paired.csv")
    assert [r["metric"] for r in paired[:3]] == [
        "h1_tail_mean",
        "h2_tail_mean",
        "mean_centroid_distance_final",
    ]
    for row in paired[:3]:
        seed = int(row["seed"])
        value = runs[("paper-static-consensus", seed)][row["metric"]]
        base = runs[("paper-static-cvt", seed)][row["metric"]]
        assert float(row["ratio"]) == value / base
    ratios = _table(tmp_path / "paired_aggregate.csv")
    assert {r["metric"] for r in ratios} >= {"h1_tail_mean", "h2_tail_mean"}
    assert all(r["n"] == "2" for r in ratios if r["metric"] == "h2_tail_mean")


def test_sweep_json_holds_the_spec(tmp_path: Path):
    import json

    assert _sweep(tmp_path, "--grid", "robots.count=4,6", seeds="0") == 0
    document = json.loads((tmp_path / "sweep.json").read_text())
    assert document["seeds"] == [0] and document["grid"] == {"robots.count": ["4", "6"]}
    assert document["backend"] == "local" and "git_commit" in document["provenance"]


def test_sigterm_stops_the_sweep_and_records_every_run(tmp_path: Path):
    command = [sys.executable, "-m", "masnet_mj", "sweep", "paper-static-cvt", "--seeds", "0-5"]
    command += ["--duration", "60", "--out", str(tmp_path), "--jobs", "2"]
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    process = subprocess.Popen(command, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 60
    while not list((tmp_path / "runs").glob("*/.masnet-staging/metrics.partial.csv")):
        assert time.monotonic() < deadline and process.poll() is None
        time.sleep(0.1)
    process.send_signal(signal.SIGTERM)
    assert process.wait(timeout=60) == 128 + signal.SIGTERM
    rows = _table(tmp_path / "runs.csv")
    assert len(rows) == 6 and {r["status"] for r in rows} <= {"complete", "interrupted"}
    started = [r for r in rows if r["folder"]]
    assert started and all(
        r["reason"] == "stopped by SIGTERM" for r in started if r["status"] != "complete"
    )
    assert all(r["reason"] == "not run: the sweep was stopped" for r in rows if not r["folder"])


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (
            ["--backend", "dask"],
            "masnet-mj: --backend dask: unknown backend. Available: local, ray\n",
        ),
        (["--jobs", "0"], "masnet-mj: --jobs: must be at least 1, got 0\n"),
        (
            ["--grid", "robot.count=1,2"],
            "masnet-mj: --grid robot.count: unknown section. Available: arena, field, sensors, sources, robots, control, policy, safety, gas, network\n",
        ),
        (
            ["--grid", "robots.cnt=1,2"],
            "masnet-mj: --grid robots.cnt: unknown key. Available keys: count, positions, start_box, min_separation\n",
        ),
    ],
)
def test_bad_sweep_options_are_one_line_exit_2(tmp_path: Path, capsys, extra, message):
    argv = ["sweep", "paper-static-cvt", "--seeds", "0", "--out", str(tmp_path), *extra]
    assert main(argv) == 2
    assert capsys.readouterr().err == message


def test_a_stopped_sweep_counts_only_runs_of_its_own_scenario(tmp_path: Path):
    from masnet_mj.experiments.sweep import _not_recorded

    assert _sweep(tmp_path, seeds="0-1") == 0  # --duration 0.2
    for duration, status in ((0.2, "complete"), (0.4, "interrupted")):
        spec = build_spec(["paper-static-cvt"], "0-1", duration=duration)
        records = [_not_recorded(task, tmp_path / "runs") for task in spec.tasks()]
        assert [r["status"] for r in records] == [status, status]
        if status == "interrupted":  # another sweep's runs, not this one's
            assert {r["reason"] for r in records} == {"not run: the sweep was stopped"}


def test_sighup_to_the_sweeps_process_group_is_a_stop(tmp_path: Path):
    """A closed terminal: every process of the group gets SIGHUP, the helpers too."""
    command = [sys.executable, "-m", "masnet_mj", "sweep", "paper-static-cvt", "--seeds", "0-5"]
    command += ["--duration", "60", "--out", str(tmp_path), "--jobs", "2"]
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    process = subprocess.Popen(
        command, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True
    )
    deadline = time.monotonic() + 60
    while not list((tmp_path / "runs").glob("*/.masnet-staging/metrics.partial.csv")):
        assert time.monotonic() < deadline and process.poll() is None
        time.sleep(0.1)
    os.killpg(process.pid, signal.SIGHUP)
    _, err = process.communicate(timeout=60)
    assert process.returncode == 128 + signal.SIGHUP
    assert b"Traceback" not in err and b"BrokenProcessPool" not in err
    rows = _table(tmp_path / "runs.csv")
    assert {r["status"] for r in rows} <= {"complete", "interrupted"}
    started = [r for r in rows if r["folder"]]
    assert started and {r["reason"] for r in started if r["status"] != "complete"} <= {
        "stopped by SIGHUP",
        "stopped by SIGTERM",  # the sweep forwards SIGTERM to the workers it stops
    }
    # a task that would only start after the stop is not run: no folder of tick 0 alone
    for row in started:
        summary = json.loads((tmp_path / row["folder"] / "summary.json").read_text())
        assert summary["sim_time_s"] > 0


def test_the_baseline_runs_once_per_point_of_the_keys_that_affect_it(tmp_path: Path):
    grid = ["policy.encroach_gain=0.5,0.8", "robots.count=4,6"]
    spec = build_spec(
        ["paper-static-consensus"], "0-1", grid=grid, duration=0.2, baseline="paper-static-cvt"
    )
    outcome = run_sweep(spec, tmp_path, jobs=2)
    assert outcome.exit_status == 0
    folders = sorted(p.name for p in (tmp_path / "runs").iterdir())
    assert len(folders) == 8 + 4  # 2 x 2 x 2 compared; the baseline 2 x 2, not 8
    assert sum(name.startswith("paper-static-cvt__") for name in folders) == 4
    runs = _table(tmp_path / "runs.csv")
    base = {(r["robots.count"], r["seed"]): r for r in runs if r["scenario"] == "paper-static-cvt"}
    assert len(base) == 4 and all(r["policy.encroach_gain"] == "" for r in base.values())
    paired = [r for r in _table(tmp_path / "paired.csv") if r["metric"] == "h2_tail_mean"]
    assert len(paired) == 8  # every compared run has its baseline
    for row in paired:
        assert row["baseline_value"] == base[(row["robots.count"], row["seed"])]["h2_tail_mean"]
    groups = [
        (r["scenario"], r["policy.encroach_gain"], r["robots.count"])
        for r in _table(tmp_path / "aggregate.csv")
        if r["metric"] == "h2_tail_mean"
    ]
    assert ("paper-static-cvt", "", "4") in groups and len(groups) == 4 + 2
