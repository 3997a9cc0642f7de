"""Every path a command writes is tried before the run and confined to the folder it chose.

A run's folder and its recording are tried for writing (a real file created and removed, and
the folders the try created removed again) before the world is built, so a bad path costs no
run time and leaves nothing behind. The folder's file system must have room for more than an
empty file (:data:`MIN_FREE_BYTES`; a full disk accepts an empty file). :func:`check_distinct`
is the one place where every command's paths are checked against each other.
"""

from __future__ import annotations

import errno
import os
import tempfile
from collections.abc import Sequence
from pathlib import Path

from masnet_mj.exceptions import OutputError
from masnet_mj.output.transaction import STAGING

#: The files a run writes into its folder; a recording may not take one of these names.
RUN_FILES = (
    "summary.json",
    "metrics.csv",
    "scenario.toml",
    "trajectories.npz",
    "metrics.partial.csv",
    ".series.partial.f64",
    STAGING,
)


#: Bytes the probe writes (and syncs) into a folder before a run.
PROBE_BYTES = 4096
#: Free space a folder's file system must have before a run starts [bytes]; a short run's
#: files take about this much.
MIN_FREE_BYTES = 256 * 1024


def _free_bytes(path: Path) -> int | None:
    """Bytes free to an ordinary user on ``path``'s file system, or None if unknown."""
    try:
        stats = os.statvfs(path)
    except (OSError, AttributeError):  # not POSIX, or a file system that does not say
        return None
    return stats.f_bavail * stats.f_frsize


def disk_full(folder: Path) -> bool:
    """Whether ``folder``'s file system has less than :data:`MIN_FREE_BYTES` free (the likely
    reason of a writer thread's failure that only says it stopped)."""
    free = _free_bytes(folder)
    return free is not None and free < MIN_FREE_BYTES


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
        try:
            # Some bytes, synced: a full disk still takes an empty file (and a write that
            # only reaches the page cache).
            os.write(fd, bytes(PROBE_BYTES))
            os.fsync(fd)
        finally:
            os.close(fd)
            os.unlink(probe)
        free = _free_bytes(path)
        if free is not None and free < MIN_FREE_BYTES:
            raise OSError(errno.ENOSPC, f"{os.strerror(errno.ENOSPC)}: {free // 1024} KiB free")
    except (OSError, ValueError) as exc:
        raise OutputError(f"{flag} {shown}: cannot be written ({_reason(exc)})") from None
    finally:
        for p in reversed(created):
            try:
                p.rmdir()
            except OSError:
                pass


def probe_file(path: Path, flag: str) -> None:
    """Fail unless ``path`` can be created or replaced, on a disk with room; leave no trace.

    Only a regular file (or a new one) is an output: a device (``/dev/full``, ``/dev/null``)
    or a pipe would take the recording nowhere, or fail half way.

    Raises:
        OutputError: ``--rrd PATH: reason``.
    """
    try:
        resolved = path.resolve()
        if resolved.is_dir():
            raise OutputError(f"{flag} {path}: is a folder")
        if resolved.exists():
            if not resolved.is_file():
                raise OutputError(f"{flag} {path}: is not a regular file")
            if not os.access(resolved, os.W_OK):
                raise OutputError(f"{flag} {path}: cannot be written (permission denied)")
    except (OSError, ValueError) as exc:
        raise OutputError(f"{flag} {path}: cannot be written ({_reason(exc)})") from None
    # Creating the folders and a file in them, with room to spare, is the folder's probe
    # (which removes the folders it created again).
    folder_existed = resolved.parent.is_dir()
    probe_folder(resolved.parent, flag, shown=path)
    if resolved.exists() or not folder_existed:
        return
    try:
        with open(resolved, "xb"):
            pass
        os.unlink(resolved)
    except (OSError, ValueError) as exc:
        raise OutputError(f"{flag} {path}: cannot be written ({_reason(exc)})") from None


def check_distinct(
    scenario_file: Path | None,
    out_dir: Path | None,
    rrd: Path | None = None,
    video: Path | None = None,
    inputs: Sequence[tuple[str, Path]] = (),
    video_flag: str = "--video",
) -> None:
    """No output is an input or another output: the one check of every command's paths.

    Paths are compared resolved (symlinks followed, ``..`` removed), so two spellings of one
    file are one file. An output file may not be the scenario or another input, the output
    folder or a folder above it, one of the run's own files or its staging folder (see
    :data:`RUN_FILES`), or the other output file; the output folder may not be the scenario
    file or lie inside an output file.

    Args:
        scenario_file: The scenario being run (or None).
        out_dir: The run's folder (or None: no folder is written).
        rrd: The ``--rrd`` recording, if any.
        video: The ``--video`` file, if any.
        inputs: Further files read, as ``(what, path)`` (``video``'s recording).
        video_flag: The option that names the video (``video``'s is ``--out``).

    Raises:
        OutputError: One line naming the flag and the clash.
    """
    read = [("the scenario file", scenario_file)] if scenario_file is not None else []
    read += [(what, path) for what, path in inputs]
    sources = [(what, shown, _resolve(shown, what)) for what, shown in read]
    folder = _resolve(out_dir, "--out") if out_dir is not None else None
    if folder is not None and out_dir is not None:
        _check_folder(folder, out_dir, sources)
    files = [(flag, p, _resolve(p, flag)) for flag, p in (("--rrd", rrd), (video_flag, video)) if p]
    for i, (flag, shown, target) in enumerate(files):
        for what, given, source in sources:
            if target == source:
                raise OutputError(f"{flag} {shown}: is {what} {given}")
        if folder is not None and out_dir is not None:
            _check_file_against_folder(f"{flag} {shown}", target, folder, out_dir)
        _check_file_name(f"{flag} {shown}", target)
        for other_flag, other, resolved in files[:i]:
            if target == resolved:
                raise OutputError(f"{flag} {shown}: is also {other_flag} {other}")


def _check_folder(folder: Path, out_dir: Path, sources: list[tuple[str, Path, Path]]) -> None:
    if folder.name in RUN_FILES:
        # A folder named summary.json (or the staging folder) inside another folder would
        # make that one look like a run.
        raise OutputError(f"--out {out_dir}: is named like one of a run's own files")
    if STAGING in folder.parts:  # the next writer of the folder above would remove it
        raise OutputError(f"--out {out_dir}: is inside another run's staging folder")
    for what, shown, source in sources:
        if folder == source or source in folder.parents:
            raise OutputError(f"--out {out_dir}: is {what} {shown}")


def _check_file_name(shown: str, target: Path) -> None:
    if target.name in RUN_FILES:  # in any folder: it would pass for (part of) a run
        raise OutputError(f"{shown}: is named like one of a run's own files")
    if STAGING in target.parts:  # a run's staging: removed by its next writer
        raise OutputError(f"{shown}: is inside a run's staging folder")


def _check_file_against_folder(shown: str, target: Path, folder: Path, out_dir: Path) -> None:
    if target.parent == folder and target.name in RUN_FILES:
        raise OutputError(f"{shown}: is one of the run's own files in --out {out_dir}")
    if target == folder or target in folder.parents:
        raise OutputError(f"{shown}: is the output folder --out {out_dir}")
    if folder in target.parents and STAGING in target.relative_to(folder).parts:
        raise OutputError(f"{shown}: is inside the staging folder of --out {out_dir}")


def _resolve(path: Path, flag: str) -> Path:
    try:
        return path.resolve()
    except (OSError, ValueError) as exc:
        raise OutputError(f"{flag} {path}: cannot be written ({_reason(exc)})") from None


def same_file(a: Path, b: Path) -> bool:
    """Whether ``a`` and ``b`` are one existing file (through symlinks and hard links)."""
    try:
        return os.path.samefile(a, b)
    except (OSError, ValueError):
        return False


def inside(path: Path, folder: Path) -> Path:
    """``path``, after checking that it lies inside ``folder``.

    Raises:
        OutputError: If it does not (a bug, or a name that escaped its checks).
    """
    resolved, root = path.resolve(), folder.resolve()
    if root not in resolved.parents:
        raise OutputError(f"{path}: refusing to write outside {folder}")
    return path
