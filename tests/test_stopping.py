"""Results survive signals and kills: real subprocesses, real signals."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from rrd_helpers import rrd_verify

from masnet_mj.output import STAGING
from masnet_mj.output.run_folder import RESULT_FILES

SCENARIO = Path(__file__).resolve().parent.parent / "scenarios" / "paper-dynamic-consensus.toml"


def _start(out: Path, *extra: str) -> subprocess.Popen[str]:
    return subprocess.Popen(
        [sys.executable, "-m", "masnet_mj", "run", str(SCENARIO), "--out", str(out), *extra],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def _wait_until_running(out: Path, rows: int = 20, timeout: float = 60.0) -> None:
    """Until the run has flushed some rows (the partial file is flushed every 2 s)."""
    partial = out / STAGING / "metrics.partial.csv"
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if partial.exists() and partial.read_text().count("\n") > rows:
            return
        time.sleep(0.1)
    raise AssertionError("the run did not start")


@pytest.mark.parametrize(
    ("signum", "status"), [(signal.SIGTERM, 143), (signal.SIGHUP, 129), (signal.SIGINT, 130)]
)
def test_a_stop_signal_writes_the_results_so_far(tmp_path, signum, status):
    out, rrd = tmp_path / "out", tmp_path / "run.rrd"
    process = _start(out, "--rrd", str(rrd))
    _wait_until_running(out)
    process.send_signal(signum)
    _, err = process.communicate(timeout=60)
    assert process.returncode == status, err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "interrupted" and 0 < summary["sim_time_s"] < 60
    rows = (out / "metrics.csv").read_text().count("\n") - 1
    assert rows == round(summary["sim_time_s"] * 50) + 1
    assert sorted(p.name for p in out.iterdir()) == sorted(RESULT_FILES)
    verify = rrd_verify(rrd)
    assert verify.returncode == 0, verify.stderr


def test_two_quick_ctrl_c_still_write_the_results(tmp_path):
    out = tmp_path / "out"
    process = _start(out)
    _wait_until_running(out)
    process.send_signal(signal.SIGINT)
    time.sleep(0.02)
    process.send_signal(signal.SIGINT)
    process.communicate(timeout=60)
    assert process.returncode == 130
    assert json.loads((out / "summary.json").read_text())["status"] == "interrupted"


def test_a_kill_leaves_the_rows_up_to_the_last_flush(tmp_path):
    out = tmp_path / "out"
    process = _start(out)
    _wait_until_running(out, rows=100)
    os.kill(process.pid, signal.SIGKILL)
    process.communicate(timeout=60)
    lines = (out / STAGING / "metrics.partial.csv").read_text().splitlines()
    assert lines[0].startswith("t,h1,h2,") and len(lines) > 100
    # whole rows only, each with every column, times in order
    width = len(lines[0].split(","))
    assert all(len(line.split(",")) == width for line in lines[1:])
    times = [float(line.split(",")[0]) for line in lines[1:]]
    assert times == sorted(times) and times[0] == 0.0
    assert not (out / "summary.json").exists()


def test_a_signal_while_the_world_is_built_is_an_interruption(tmp_path):
    out = tmp_path / "out"
    process = _start(out, "--set", "robots.count=300", "--set", "robots.start_box=[[0,0],[1,1]]")
    # The staging folder is made when the folder is locked, just before the world is built: a
    # signal from then on is the command's. (Not a fixed sleep: on a loaded machine Python's
    # own start-up, before any handler exists, can outlast it.)
    staging = out / STAGING
    deadline = time.monotonic() + 60
    while not staging.is_dir() and process.poll() is None and time.monotonic() < deadline:
        time.sleep(0.01)
    process.send_signal(signal.SIGTERM)
    _, err = process.communicate(timeout=60)
    assert process.returncode == 143 and "Traceback" not in err, err
    assert not staging.exists()  # dropped (stopped while building) or committed (running)


@pytest.mark.parametrize(
    ("first", "second"),
    [
        (signal.SIGTERM, signal.SIGTERM),
        (signal.SIGINT, signal.SIGINT),
        (signal.SIGTERM, signal.SIGINT),
    ],
)
@pytest.mark.parametrize("during", ["recorder", "folder"])
def test_a_signal_while_the_files_are_closed_waits_for_them(
    tmp_path, monkeypatch, capsys, first, second, during
):
    """A stop signal, and a second one while the recording is closed or the folder written:
    every file is still finished (the second signal only waits)."""
    from masnet_mj.cli import main
    from masnet_mj.output import run_folder
    from masnet_mj.recording import recorder
    from masnet_mj.simulation import Simulation

    real_run, real_close = Simulation.run, recorder.Recorder.close
    real_commit = run_folder.RunFolder._commit

    def run_then_stop(self, *args, **kwargs):
        def stop(state):
            if state.tick == 3:  # during the run: it stops after this tick
                os.kill(os.getpid(), first)

        kwargs["observers"] = [*kwargs.get("observers", []), stop]
        return real_run(self, *args, **kwargs)

    def close_with_signal(self):
        os.kill(os.getpid(), second)
        return real_close(self)

    def commit_with_signal(self, result):
        os.kill(os.getpid(), second)
        return real_commit(self, result)

    monkeypatch.setattr(Simulation, "run", run_then_stop)
    if during == "recorder":
        monkeypatch.setattr(recorder.Recorder, "close", close_with_signal)
    else:
        monkeypatch.setattr(run_folder.RunFolder, "_commit", commit_with_signal)
    out, rrd = tmp_path / "out", tmp_path / "run.rrd"
    code = main(["run", str(SCENARIO), "--out", str(out), "--rrd", str(rrd), "--duration", "5"])
    assert code == 128 + first
    assert json.loads((out / "summary.json").read_text())["status"] == "interrupted"
    assert sorted(p.name for p in out.iterdir()) == sorted(RESULT_FILES)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out", "run.rrd"]  # no .partial
    verify = rrd_verify(rrd)
    assert verify.returncode == 0, verify.stderr
