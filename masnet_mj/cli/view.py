"""``masnet-mj view``: open a saved recording in the Rerun viewer, native or in a browser.

Both run the viewer that ships with rerun-sdk (``python -m rerun_cli``), so it is the one
matching the installed SDK whatever is on PATH. The native viewer is always a new one
(``--new``), never a viewer already listening on Rerun's port that would be handed the file.
``--web`` serves Rerun's web viewer and the recording on local ports and prints the address;
it needs no display (open it over SSH with ``ssh -L PORT:127.0.0.1:PORT`` for both ports).
"""

from __future__ import annotations

import argparse
import os
import signal
import socket
import subprocess
import sys
from pathlib import Path
from typing import Any
from urllib.parse import quote

from masnet_mj.cli.common import EXIT_INTERRUPTED

VIEWER = (sys.executable, "-m", "rerun_cli")
#: Where ``--web`` listens: this machine only.
HOST = "127.0.0.1"


def add_parser(sub: Any) -> None:
    """The ``view`` subcommand."""
    view = sub.add_parser("view", help="open a saved recording in the Rerun viewer")
    view.add_argument("rrd", type=Path, metavar="FILE", help="a .rrd recording")
    view.add_argument(
        "--web",
        action="store_true",
        help="serve the web viewer on a local port and print its address (no display needed)",
    )
    view.add_argument(
        "--port",
        type=int,
        default=0,
        metavar="N",
        help="--web: HTTP port of the web viewer (default: a free one); "
        "the recording is served on another free port",
    )


def main(args: argparse.Namespace) -> int:
    """Open the viewer; returns its exit status."""
    from masnet_mj import versions
    from masnet_mj.exceptions import OutputError

    if not args.rrd.is_file():
        raise OutputError(f"{args.rrd}: no such recording")
    versions.check_supported("rerun-sdk", "masnet-mj view")
    if args.web:
        return serve_web(args.rrd, args.port)
    if args.port:
        raise OutputError("--port: needs --web")
    if sys.platform.startswith("linux") and not (
        os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")
    ):
        raise OutputError(
            f"view: no display for the viewer; serve it to a browser with "
            f"masnet-mj view --web {args.rrd}"
        )
    return subprocess.call([*VIEWER, "--new", str(args.rrd)])


def free_port() -> int:
    """A TCP port on HOST that nothing listens on (now)."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as probe:
        probe.bind((HOST, 0))
        return int(probe.getsockname()[1])


def web_command(rrd: Path, web_port: int, grpc_port: int) -> list[str]:
    """The viewer's command line that serves rrd to browsers."""
    return [
        *VIEWER,
        "--serve-web",
        "--bind",
        HOST,
        "--web-viewer-port",
        str(web_port),
        "--port",
        str(grpc_port),
        str(rrd),
    ]


def web_url(web_port: int, grpc_port: int) -> str:
    """The address that opens the web viewer on the served recording."""
    proxy = quote(f"rerun+http://{HOST}:{grpc_port}/proxy", safe="")
    return f"http://{HOST}:{web_port}/?url={proxy}"


def _interrupt(signum: int, frame: Any) -> None:
    raise KeyboardInterrupt


def serve_web(rrd: Path, web_port: int = 0) -> int:
    """Serve rrd in Rerun's web viewer until Ctrl-C; returns the server's exit status."""
    web_port = web_port or free_port()
    grpc_port = free_port()
    # The server's own log only from warnings up: its INFO lines would bury the address.
    env = {**os.environ, "RUST_LOG": os.environ.get("RUST_LOG", "warn")}
    # Its own process group: the wrapper and the viewer binary it starts are stopped together.
    server = subprocess.Popen(
        web_command(rrd, web_port, grpc_port),
        stdout=subprocess.DEVNULL,
        env=env,
        start_new_session=True,
    )
    print(f"serving {rrd} at {web_url(web_port, grpc_port)}", flush=True)
    print(
        f"  from another machine: ssh -L {web_port}:{HOST}:{web_port} "
        f"-L {grpc_port}:{HOST}:{grpc_port} HOST, then open the address; Ctrl-C stops",
        flush=True,
    )
    # SIGTERM (kill, timeout, a test's cleanup) as Ctrl-C: the server is stopped, not orphaned.
    signal.signal(signal.SIGTERM, _interrupt)
    try:
        return server.wait()
    except KeyboardInterrupt:
        os.killpg(server.pid, signal.SIGTERM)
        server.wait(timeout=10)
        return EXIT_INTERRUPTED
