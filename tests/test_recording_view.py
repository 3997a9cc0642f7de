"""``masnet-mj view``: the native viewer needs a display and is its own; --web serves a page."""

from __future__ import annotations

import os
import re
import subprocess
import sys
import time
import urllib.parse
import urllib.request
from pathlib import Path

from rerun.chunk import RrdReader
from rrd_helpers import MASNET, ROOT, masnet, record_small


def test_view_without_display_says_to_use_web(tmp_path: Path) -> None:
    rrd = tmp_path / "run.rrd"
    rrd.write_bytes(b"")
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    done = masnet("view", str(rrd), env=env)
    assert done.returncode == 2
    assert done.stderr.strip() == (
        f"masnet-mj: view: no display for the viewer; serve it to a browser with "
        f"masnet-mj view --web {rrd}"
    )


def test_view_starts_its_own_viewer_and_returns_its_status(tmp_path: Path, monkeypatch) -> None:
    from masnet_mj import cli

    rrd = tmp_path / "run.rrd"
    rrd.write_bytes(b"")
    launched: list[list[str]] = []

    def call(argv: list[str]) -> int:
        launched.append(argv)
        return 7

    monkeypatch.setenv("DISPLAY", ":0")
    monkeypatch.setattr(cli.view.subprocess, "call", call)
    assert cli.main(["view", str(rrd)]) == 7
    assert launched == [[sys.executable, "-m", "rerun_cli", "--new", str(rrd)]]


def test_view_web_serves_the_viewer_page_and_the_recording(tmp_path: Path) -> None:
    rrd = tmp_path / "run.rrd"
    record_small(rrd, hz=10.0, duration=0.3)
    server = subprocess.Popen(
        [*MASNET, "view", "--web", str(rrd)],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    pulled = tmp_path / "pulled.rrd"
    try:
        assert server.stdout is not None
        line = server.stdout.readline()
        match = re.match(r"serving .* at (http://127\.0\.0\.1:(\d+)/\?url=(\S+))$", line.strip())
        assert match, line
        page = None
        for _ in range(60):  # the server takes a moment to listen
            try:
                with urllib.request.urlopen(match[1], timeout=5) as response:
                    page = response.read().decode()
                break
            except OSError:
                time.sleep(0.5)
        assert page is not None and "Rerun" in page and "re_viewer" in page
        # What the page's url= loads: the recording, pulled from the server's gRPC proxy.
        proxy = urllib.parse.unquote(match[3])
        pull = subprocess.Popen(
            [sys.executable, "-m", "rerun_cli", "--save", str(pulled), "--connect", proxy],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        entities: set[str] = set()
        for _ in range(60):
            time.sleep(0.5)
            if pulled.exists() and pulled.stat().st_size > 0:
                try:
                    entities = {chunk.entity_path for chunk in RrdReader(pulled).stream()}
                except (ValueError, OSError):
                    continue
                if "/arena/robots" in entities:
                    break
        pull.terminate()
        pull.wait(timeout=10)
        assert {"/arena/robots", "/metrics/log10/h2"} <= entities
    finally:
        server.terminate()
        assert server.wait(timeout=10) == 130
    # The web viewer went with it (SIGTERM stops the server it started).
    time.sleep(1.0)
    try:
        urllib.request.urlopen(match[1], timeout=2)
        left_running = True
    except OSError:
        left_running = False
    assert not left_running, "the web viewer outlived masnet-mj view"
