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
