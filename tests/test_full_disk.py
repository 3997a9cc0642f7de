"""A disk that is full, or fills during the run: one line, exit 2, the previous run kept.

The real cases run on a 300 KiB tmpfs (``mount -t tmpfs``, which needs root on Linux) and are
skipped where it cannot be mounted; ``/dev/full`` and monkeypatched writes run everywhere.
"""

from __future__ import annotations

import errno
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from masnet_mj.cli import main
from masnet_mj.output.run_folder import RESULT_FILES

SCENARIO = Path(__file__).resolve().parent.parent / "scenarios" / "paper-static-cvt.toml"


def _cli(*args: object) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "masnet_mj", *map(str, args)],
        capture_output=True,
        text=True,
        timeout=300,
    )


@pytest.fixture
def small_disk(tmp_path):
    """A 600 KiB file system, or a skip: room for a short run and the 256 KiB the --out probe
    asks for, not for a 40 s run."""
    disk = tmp_path / "disk"
    disk.mkdir()
    if shutil.which("mount") is None or not sys.platform.startswith("linux"):
        pytest.skip("no mount(8)")
    mounted = subprocess.run(
        ["mount", "-t", "tmpfs", "-o", "size=600k", "tmpfs", str(disk)], capture_output=True
    )
    if mounted.returncode != 0:
        pytest.skip("a tmpfs cannot be mounted here (not root?)")
    try:
        yield disk
    finally:
        subprocess.run(["umount", str(disk)], capture_output=True)


def _fill(disk: Path) -> None:
    fd = os.open(disk / "filler", os.O_WRONLY | os.O_CREAT)
    try:
        while True:
            os.write(fd, bytes(4096))
    except OSError as exc:
        assert exc.errno == errno.ENOSPC
    finally:
        os.close(fd)


def _files(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in folder.iterdir()}


def test_a_disk_that_fills_during_the_run(small_disk):
    out = small_disk / "o"
    assert _cli("run", SCENARIO, "--duration", "0.2", "--out", out).returncode == 0
    before = _files(out)
    done = _cli("run", SCENARIO, "--duration", "40", "--out", out, "--replace")
    assert done.returncode == 2 and "Traceback" not in done.stderr
    assert done.stderr == f"masnet-mj: --out {out}: cannot be written (No space left on device)\n"
    assert "paper-static-cvt: ran 40.00 s" in done.stdout and "wrote" not in done.stdout
    assert _files(out) == before  # the previous run, whole; no staging folder


def test_a_comparison_that_fills_the_disk_shows_what_ran(small_disk):
    out = small_disk / "o"
    done = _cli("compare", SCENARIO, SCENARIO, "--duration", "40", "--out", out)
    assert done.returncode == 2 and "Traceback" not in done.stderr
    assert done.stderr.count("\n") == 1 and "No space left on device" in done.stderr
    # the first run's row, computed though not saved; the second never ran
    table = [line for line in done.stdout.splitlines() if line.startswith("paper-static-cvt ")]
    assert len(table) == 1
    assert not (out / "paper-static-cvt" / "summary.json").exists()
    assert not (out / "paper-static-cvt-2").exists() or not any(
        (out / "paper-static-cvt-2").iterdir()
    )


def test_an_already_full_disk_is_refused_before_the_run(small_disk):
    _fill(small_disk)
    done = _cli("run", SCENARIO, "--duration", "0.2", "--out", small_disk / "o")
    assert done.returncode == 2 and done.stdout == ""
    assert done.stderr.startswith(
        f"masnet-mj: --out {small_disk / 'o'}: cannot be written (No space"
    )
    assert done.stderr.count("\n") == 1 and sorted(os.listdir(small_disk)) == ["filler"]


def test_a_recording_that_fills_the_disk(small_disk, tmp_path):
    rrd = small_disk / "run.rrd"
    done = _cli("run", SCENARIO, "--duration", "16", "--out", tmp_path / "o", "--rrd", rrd)
    assert done.returncode == 2
    # one line of ours, none of Rerun's own; the run's own files written elsewhere
    assert done.stderr == f"masnet-mj: --rrd {rrd}: cannot be written (No space left on device)\n"
    assert "ran 16.00 s" in done.stdout and (tmp_path / "o" / "summary.json").exists()
    assert os.listdir(small_disk) == []  # no half recording left


@pytest.mark.skipif(not Path("/dev/full").exists(), reason="no /dev/full")
def test_a_device_is_not_a_recording(tmp_path, capsys):
    code = main(["run", str(SCENARIO), "--out", str(tmp_path / "o"), "--rrd", "/dev/full"])
    assert code == 2
    assert capsys.readouterr().err == "masnet-mj: --rrd /dev/full: is not a regular file\n"
    assert not (tmp_path / "o").exists()


def test_a_full_disk_for_the_sweep_tables_is_one_line(tmp_path, capsys, monkeypatch):
    from masnet_mj.experiments import tables

    def full(path, text):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(tables, "write_atomic", full)
    sweep = ["sweep", str(SCENARIO), "--seeds", "0", "--duration", "0.1", "--jobs", "1"]
    code = main([*sweep, "--out", str(tmp_path)])
    assert code == 2
    assert capsys.readouterr().err == (
        f"masnet-mj: --out {tmp_path}: cannot be written (No space left on device)\n"
    )
    assert sorted(
        p.name for p in (tmp_path / "runs" / os.listdir(tmp_path / "runs")[0]).iterdir()
    ) == sorted(RESULT_FILES)
