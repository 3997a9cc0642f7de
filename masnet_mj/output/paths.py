"""Every path a command writes is tried before the run and confined to the folder it chose.

A run's folder and its recording are tried for writing (a real file created and removed, and
the folders the try created removed again) before the world is built, so a bad path costs no
run time and leaves nothing behind. Neither may be the scenario file, nor the other output.
"""

from __future__ import annotations

import errno
import os
import tempfile
from pathlib import Path

from masnet_mj.exceptions import OutputError

#: The files a run writes into its folder; a recording may not take one of these names.
RUN_FILES = (
    "summary.json",
    "metrics.csv",
    "scenario.toml",
    "trajectories.npz",
    "metrics.partial.csv",
    ".series.partial.f64",
)


def _reason(exc: BaseException) -> str:
    if isinstance(exc, ValueError):  # os functions reject a NUL byte with ValueError
        return "contains a NUL byte"
    if isinstance(exc, OSError) and exc.errno == errno.ENAMETOOLONG:
        return "name too long"
    if isinstance(exc, OSError):
        return exc.strerror or exc.__class__.__name__
    return str(exc)


def probe_folder(folder: Path, flag: str, shown: Path | None = None) -> None:
    """Fail unless a file can be created in ``folder`` (created if missing); leave no trace.

    Args:
        folder: The folder to try.
        flag: The option that named it, for messages.
        shown: The path messages name (default ``folder``).

    Raises:
        OutputError: ``--out PATH: reason``.
    """
    shown = folder if shown is None else shown
    created: list[Path] = []
    try:
        path = folder.resolve()
        if path.exists() and not path.is_dir():
            raise OutputError(f"{flag} {shown}: {path} exists and is not a folder")
        missing = [p for p in [path, *path.parents] if not p.exists()]
        for p in reversed(missing):
            p.mkdir()
            created.append(p)
        fd, probe = tempfile.mkstemp(dir=path, prefix=".masnet-probe-")
        os.close(fd)
        os.unlink(probe)
    except (OSError, ValueError) as exc:
        raise OutputError(f"{flag} {shown}: cannot be written ({_reason(exc)})") from None
    finally:
        for p in reversed(created):
            try:
                p.rmdir()
            except OSError:
                pass


def probe_file(path: Path, flag: str) -> None:
    """Fail unless ``path`` can be created or replaced; leave no trace.

    Raises:
        OutputError: ``--rrd PATH: reason``.
    """
    try:
        resolved = path.resolve()
        if resolved.is_dir():
            raise OutputError(f"{flag} {path}: is a folder")
        if resolved.exists():
            if not os.access(resolved, os.W_OK):
                raise OutputError(f"{flag} {path}: cannot be written (permission denied)")
            return
    except (OSError, ValueError) as exc:
        raise OutputError(f"{flag} {path}: cannot be written ({_reason(exc)})") from None
    if not resolved.parent.is_dir():
        # Creating the folders and a file in them is what the probe of the folder tries.
        probe_folder(resolved.parent, flag, shown=path)
        return
    try:
        with open(resolved, "xb"):
            pass
        os.unlink(resolved)
    except (OSError, ValueError) as exc:
        raise OutputError(f"{flag} {path}: cannot be written ({_reason(exc)})") from None


def check_distinct(scenario_file: Path, out_dir: Path, rrd: Path | None) -> None:
    """Neither output is the scenario file; the recording is not one of the run's files.

    Raises:
        OutputError: One line naming the flag and the clash.
    """
    scenario = scenario_file.resolve()
    folder = _resolve(out_dir, "--out")
    if folder == scenario or scenario in folder.parents:
        raise OutputError(f"--out {out_dir}: is the scenario file")
    if rrd is None:
        return
    recording = _resolve(rrd, "--rrd")
    if recording == scenario:
        raise OutputError(f"--rrd {rrd}: is the scenario file {scenario_file}")
    if recording.parent == folder and recording.name in RUN_FILES:
        raise OutputError(f"--rrd {rrd}: is one of the run's own files in --out {out_dir}")
    if recording == folder or recording in folder.parents:
        raise OutputError(f"--rrd {rrd}: is the output folder --out {out_dir}")


def _resolve(path: Path, flag: str) -> Path:
    try:
        return path.resolve()
    except (OSError, ValueError) as exc:
        raise OutputError(f"{flag} {path}: cannot be written ({_reason(exc)})") from None


def inside(path: Path, folder: Path) -> Path:
    """``path``, after checking that it lies inside ``folder``.

    Raises:
        OutputError: If it does not (a bug, or a name that escaped its checks).
    """
    resolved, root = path.resolve(), folder.resolve()
    if root not in resolved.parents:
        raise OutputError(f"{path}: refusing to write outside {folder}")
    return path


def distinct_folders(root: Path, names: list[str]) -> list[Path]:
    """One folder per name under ``root``; repeated names get ``-2``, ``-3``, ... suffixes."""
    seen: dict[str, int] = {}
    folders = []
    for name in names:
        seen[name] = seen.get(name, 0) + 1
        folders.append(root / (name if seen[name] == 1 else f"{name}-{seen[name]}"))
    return folders
