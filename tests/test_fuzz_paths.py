"""Fuzz the paths of ``run`` against each other, and signals at random moments (issue 23).

Invariants, whatever the combination: the exit status is in the documented set; a failure is
exactly one stderr line; the scenario file is never changed; every folder that holds a
``summary.json`` holds the other files of that one run, and no staging folder is left.
"""

from __future__ import annotations

import json
import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from masnet_mj.cli import main
from masnet_mj.output import STAGING
from masnet_mj.output.run_folder import RESULT_FILES

SCENARIO = Path(__file__).resolve().parent.parent / "scenarios" / "paper-static-cvt.toml"

#: Where an option may point, relative to the example's folder.
PLACES = [
    "s.toml",  # the scenario itself
    "link.toml",  # a symlink to it
    "out",
    "out/summary.json",
    "out/metrics.csv",
    "out/scenario.toml",
    f"out/{STAGING}",
    f"out/{STAGING}/x.rrd",
    "out/run.rrd",
    "linkout",  # a symlink to out
    "linkout/summary.json",
    "other",
    "other/run.rrd",
    "a/b/../run.rrd",
]


def _check_folders(root: Path) -> None:
    for summary in root.rglob("summary.json"):
        folder = summary.parent
        if folder.is_symlink() or any(p.is_symlink() for p in folder.parents):
            continue
        names = {p.name for p in folder.iterdir()}
        assert set(RESULT_FILES) <= names, names
        document = json.loads(summary.read_text())
        rows = (folder / "metrics.csv").read_text().count("\n") - 1
        assert rows == round(document["sim_time_s"] * 50) + 1  # the same run's rows
    assert not list(root.rglob(STAGING))


def _world(root: Path, previous: bool) -> bytes:
    (root / "s.toml").write_text(SCENARIO.read_text())
    (root / "link.toml").symlink_to(root / "s.toml")
    (root / "out").mkdir()
    (root / "linkout").symlink_to(root / "out")
    if previous:
        assert (
            main(["run", str(root / "s.toml"), "--out", str(root / "out"), "--duration", "0.1"])
            == 0
        )
    return (root / "s.toml").read_bytes()


@settings(
    max_examples=25,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(
    scenario=st.sampled_from(["s.toml", "link.toml", "out/scenario.toml"]),
    out=st.sampled_from(PLACES),
    rrd=st.one_of(st.none(), st.sampled_from(PLACES)),
    previous=st.booleans(),
    extra=st.sampled_from([[], ["--seed", "3"]]),
)
def test_paths_against_each_other(tmp_path_factory, capsys, scenario, out, rrd, previous, extra):
    root = tmp_path_factory.mktemp("paths")
    before = _world(root, previous)
    if not (root / scenario).exists():
        scenario = "s.toml"
    capsys.readouterr()
    argv = ["run", str(root / scenario), "--out", str(root / out), "--duration", "0.1", *extra]
    if rrd is not None:
        argv += ["--rrd", str(root / rrd)]
    code = main(argv)
    _, err = capsys.readouterr()
    assert code in (0, 2, 3), err
    if code == 2:
        assert err.count("\n") == 1 and err.startswith("masnet-mj: "), err
    assert (root / "s.toml").read_bytes() == before
    _check_folders(root)


def _timings() -> list[tuple[float, tuple[int, ...], bool]]:
    """Deterministic random moments: (delay [s] after the run took its folder, signals
    10 ms apart, with --rrd)."""
    rng = random.Random(23)
    signals = [signal.SIGINT, signal.SIGTERM, signal.SIGHUP]
    return [
        (
            rng.uniform(0.5, 6.0),
            tuple(rng.choice(signals) for _ in range(rng.choice([1, 2]))),
            rng.random() < 0.5,
        )
        for _ in range(6)
    ]


@pytest.mark.parametrize(("delay", "signums", "recorded"), _timings())
def test_signals_at_random_moments(tmp_path, delay, signums, recorded):
    scenario = tmp_path / "s.toml"
    scenario.write_text(SCENARIO.read_text())
    out = tmp_path / "out"
    assert main(["run", str(scenario), "--out", str(out), "--duration", "0.1"]) == 0
    before = scenario.read_bytes()
    command = [sys.executable, "-m", "masnet_mj", "run", str(scenario), "--out", str(out)]
    command += ["--duration", "3"] + (["--rrd", str(tmp_path / "run.rrd")] if recorded else [])
    process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    # From the moment the run holds its folder (Python's own imports are past: a signal
    # there meets no handler of ours, see docs/reliability.md): building, running, writing,
    # or already done.
    deadline = time.monotonic() + 120
    while not (out / STAGING).exists() and process.poll() is None:
        assert time.monotonic() < deadline
        time.sleep(0.01)
    time.sleep(delay)
    for signum in signums:
        if process.poll() is None:
            os.kill(process.pid, signum)
        time.sleep(0.01)
    _, err = process.communicate(timeout=120)
    # done, or stopped: 128 + the signal (the second, if it came while the first was being
    # handled outside the run: loading, building)
    allowed = {0} | {128 + signum for signum in signums}
    assert process.returncode in allowed, (process.returncode, err)
    assert "Traceback" not in err
    assert scenario.read_bytes() == before
    _check_folders(tmp_path)
    leftovers = [p.name for p in tmp_path.iterdir() if p.name.endswith(".partial")]
    assert leftovers == []
