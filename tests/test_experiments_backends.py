"""The backends give the same runs table: Ray's equals the local worker processes'."""

from __future__ import annotations

import csv
import sys
from pathlib import Path

import pytest

from masnet_mj.cli import main

WALL_CLOCK = ("wall_time_s", "safety_solve_ms_mean")


def _deterministic(path: Path) -> list[dict[str, str]]:
    with open(path, encoding="utf-8", newline="") as handle:
        return [{k: v for k, v in r.items() if k not in WALL_CLOCK} for r in csv.DictReader(handle)]


def _argv(out: Path, *extra: str) -> list[str]:
    return [
        *("sweep", "paper-static-cvt", "--seeds", "0-2", "--duration", "0.2"),
        *("--grid", "robots.count=0,4", "--out", str(out), "--jobs", "2", *extra),
    ]


def test_ray_runs_the_same_table_as_local_processes(tmp_path: Path):
    pytest.importorskip("ray")
    assert main(_argv(tmp_path / "local")) == 3  # robots.count=0 fails, in both
    assert main(_argv(tmp_path / "ray", "--backend", "ray")) == 3
    local = _deterministic(tmp_path / "local" / "runs.csv")
    assert local == _deterministic(tmp_path / "ray" / "runs.csv")
    assert [r["status"] for r in local] == ["failed"] * 3 + ["complete"] * 3


def test_ray_backend_without_ray_is_one_line_exit_2(tmp_path: Path, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "ray", None)  # import ray raises ImportError
    assert main(_argv(tmp_path, "--backend", "ray")) == 2
    assert capsys.readouterr().err == (
        "masnet-mj: --backend ray: Ray is not installed (pip install 'masnet-mj[ray]')\n"
    )
    assert not (tmp_path / "sweep.json").exists()


KILLER = '''
import os
import signal

from masnet_mj.policies.cvt import CvtPolicy


class Killer(CvtPolicy):
    """Algorithm 1, except that a team of five kills its own process (as the OOM killer would)."""

    def decide(self, observation, rng):
        if len(observation.positions) == 5:
            os.kill(os.getpid(), signal.SIGKILL)
        return super().decide(observation, rng)
'''


def test_a_worker_that_dies_fails_only_its_own_task(tmp_path: Path):
    import subprocess

    (tmp_path / "killer.py").write_text(KILLER)
    command = [sys.executable, "-m", "masnet_mj", "sweep", "paper-static-cvt", "--seeds", "0-1"]
    command += ["--grid", "robots.count=4,5,6", "--set", "policy.algorithm='killer:Killer'"]
    command += ["--duration", "0.2", "--out", "sweep", "--jobs", "2"]
    done = subprocess.run(command, cwd=tmp_path, capture_output=True, text=True, timeout=600)
    assert done.returncode == 3, done.stderr
    with open(tmp_path / "sweep" / "runs.csv", encoding="utf-8", newline="") as handle:
        rows = list(csv.DictReader(handle))
    statuses = {(r["robots.count"], r["seed"]): (r["status"], r["reason"]) for r in rows}
    died = ("failed", "worker process died (killed, or out of memory)")
    assert statuses == {
        (count, seed): died if count == "5" else ("complete", "")
        for count in ("4", "5", "6")
        for seed in ("0", "1")
    }
    assert "Traceback" not in done.stderr


def test_a_script_that_sweeps_unguarded_gets_a_clear_error(tmp_path: Path):
    import subprocess

    script = tmp_path / "unguarded.py"
    script.write_text(
        "import masnet_mj\n"
        "masnet_mj.sweep(['paper-static-cvt'], seeds='0', duration=0.1, out='sweep', jobs=1)\n"
    )
    done = subprocess.run(
        [sys.executable, str(script)], cwd=tmp_path, capture_output=True, text=True, timeout=300
    )
    message = (
        "sweep: the worker processes could not start; a script that runs a sweep must do so "
        'under `if __name__ == "__main__":` (each worker imports the script)'
    )
    assert done.returncode == 1
    assert done.stderr.strip().endswith(f"masnet_mj.exceptions.MasnetError: {message}")
    assert not (tmp_path / "sweep" / "runs").exists()  # nothing ran


@pytest.mark.parametrize(
    ("address", "message"),
    [
        ("127.0.0.1:1", "--ray-address 127.0.0.1:1: cannot reach Ray (Connection refused)"),
        (
            "ray://127.0.0.1:1",
            "--ray-address ray://127.0.0.1:1: cannot reach Ray (Connection refused)",
        ),
        (
            "x:y",
            "--ray-address x:y: not a Ray address (expected auto, HOST:PORT or ray://HOST:PORT)",
        ),
        (
            "nowhere",
            "--ray-address nowhere: not a Ray address (expected auto, HOST:PORT or ray://HOST:PORT)",
        ),
    ],
)
def test_a_ray_cluster_that_cannot_be_reached_is_one_line(tmp_path, capsys, address, message):
    pytest.importorskip("ray")
    code = main(_argv(tmp_path / "out", "--backend", "ray", "--ray-address", address))
    err = capsys.readouterr().err
    assert code == 2 and err.startswith(f"masnet-mj: {message}") and err.count("\n") == 1
    assert not (tmp_path / "out" / "runs").exists()


def test_no_ray_cluster_for_auto_is_one_line(tmp_path, capsys, monkeypatch):
    """--ray-address auto with no cluster to find. Ray's "auto" finds any cluster running on
    the machine (it greps the process list for a GCS server), so whether a real one is found
    depends on what else runs (CI tests both ends of the ranges side by side, each starting
    clusters of its own): Ray's answer is stood in for here."""
    ray = pytest.importorskip("ray")

    def no_cluster(*args, **kwargs):
        raise ConnectionError("Could not find any running Ray instance. Please specify one.")

    monkeypatch.setattr(ray, "init", no_cluster)
    code = main(_argv(tmp_path / "out", "--backend", "ray", "--ray-address", "auto"))
    err = capsys.readouterr().err
    assert code == 2
    assert err == (
        "masnet-mj: --ray-address auto: cannot start or reach Ray "
        "(Could not find any running Ray instance. Please specify one.)\n"
    )
    assert not (tmp_path / "out" / "runs").exists()
