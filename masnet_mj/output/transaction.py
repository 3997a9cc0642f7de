"""A folder written as a transaction: locked for one writer, staged, committed at the end.

The writer holds an exclusive lock on the folder itself (``fcntl.flock`` on the folder's own
descriptor, so no lock file is left in it) for as long as it writes: a second writer is
refused at once with one line. What the writer produces goes to :data:`STAGING`, a hidden
folder inside the output folder (the same file system, so every move is a rename), and
only :meth:`Transaction.commit` moves it into place:

1. a marker, ``STAGING/COMMIT``, lists the files to move (written atomically);
2. the folder's old ``summary.json`` is removed, then the other old result files;
3. each staged file is renamed into place, ``summary.json`` last;
4. the staging folder is removed.

So a folder that holds a ``summary.json`` holds the other files of the same run, always. A
writer killed before step 1 leaves the previous files as they were and a staging folder that
the next writer removes; one killed during steps 2-3 (a few renames) leaves no
``summary.json``, and the next writer finishes the commit from the marker before it starts.
This departs from issue 23's "one rename" (the whole set replaced by one system call): that
needs the folder itself swapped, which would also move whatever else a user keeps in it (a
recording, figures); the marker gives the same outcome once the next writer has looked.
"""

from __future__ import annotations

import contextlib
import errno
import os
import shutil
from collections.abc import Iterable
from pathlib import Path

from masnet_mj.exceptions import OutputError

try:
    import fcntl
except ImportError:  # pragma: no cover - not POSIX: no locking
    fcntl = None  # type: ignore[assignment]

#: The staging folder's name inside the output folder.
STAGING = ".masnet-staging"
#: The marker listing the staged files being moved into place.
MARKER = "COMMIT"


class FolderBusy(OutputError):
    """Another process holds the folder's lock."""


class Transaction:
    """One writer's hold on an output folder.

    Args:
        folder: The output folder (created by :meth:`open`).
        flag: The option that named it, for messages (``--out``).
        results: The names a commit replaces (the old ones are removed even where the new
            commit has no such file), ``summary.json`` among them if it is one.
    """

    def __init__(self, folder: Path, flag: str = "--out", results: Iterable[str] = ()) -> None:
        self.folder = folder
        self.flag = flag
        self.results = tuple(results)
        self._fd: int | None = None
        self._created = False

    @property
    def staging(self) -> Path:
        """Where the files go until the commit."""
        return self.folder / STAGING

    @property
    def held(self) -> bool:
        return self._fd is not None

    def open(self, stage: bool = True) -> None:
        """Create the folder, take its lock, finish or drop a dead writer's staging.

        Args:
            stage: Also create an empty staging folder.

        Raises:
            FolderBusy: Another process is writing the folder.
            OutputError: The folder cannot be created or locked.
        """
        try:
            self._created = not self.folder.exists()
            self.folder.mkdir(parents=True, exist_ok=True)
            self._fd = os.open(self.folder, os.O_RDONLY)
        except OSError as exc:
            raise OutputError(
                f"{self.flag} {self.folder}: cannot be written ({exc.strerror})"
            ) from None
        if fcntl is not None:
            try:
                fcntl.flock(self._fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError as exc:
                os.close(self._fd)
                self._fd = None
                if exc.errno in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
                    raise FolderBusy(
                        f"{self.flag} {self.folder}: another masnet-mj is writing this folder"
                    ) from None
                raise OutputError(
                    f"{self.flag} {self.folder}: cannot be locked ({exc.strerror})"
                ) from None
        try:
            self.recover()
            if stage:
                self.staging.mkdir()
        except OSError as exc:
            self.release()
            raise OutputError(
                f"{self.flag} {self.folder}: cannot be written ({exc.strerror})"
            ) from None

    def recover(self) -> None:
        """Finish a commit a dead writer began (its marker is there), else drop its staging."""
        marker = self.staging / MARKER
        if marker.is_file():
            names = marker.read_text(encoding="utf-8").split()
            self._move(names)
        if self.staging.is_dir() or self.staging.is_symlink():
            _remove(self.staging)

    def commit(self, names: Iterable[str]) -> None:
        """Move the staged files ``names`` into the folder (``summary.json`` last).

        Raises:
            OSError: A rename failed (the marker stays: the next writer finishes the commit).
        """
        ordered = sorted(names, key=lambda name: name == "summary.json")
        marker = self.staging / MARKER
        tmp = self.staging / f".{MARKER}.tmp"
        tmp.write_text("\n".join(ordered) + "\n", encoding="utf-8")
        os.replace(tmp, marker)
        self._move(ordered)
        _remove(self.staging)
        self._created = False  # it holds a run now

    def _move(self, names: list[str]) -> None:
        # The old summary first: from here until the new one lands the folder claims no run.
        (self.folder / "summary.json").unlink(missing_ok=True)
        for name in self.results:
            if name not in names:
                (self.folder / name).unlink(missing_ok=True)
        for name in sorted(names, key=lambda name: name == "summary.json"):
            staged = self.staging / name
            if staged.exists():  # a recovery: the dead writer may have moved it already
                os.replace(staged, self.folder / name)

    def abort(self) -> None:
        """Drop what was staged; the folder keeps its previous files."""
        with contextlib.suppress(OSError):
            if self.staging.exists():
                _remove(self.staging)

    def release(self) -> None:
        """Drop an uncommitted staging folder (and the folder, if this writer created it and
        it is empty) and let another writer in."""
        if self._fd is None:
            return
        self.abort()
        if self._created:
            with contextlib.suppress(OSError):
                self.folder.rmdir()  # only if empty
        if fcntl is not None:
            with contextlib.suppress(OSError):
                fcntl.flock(self._fd, fcntl.LOCK_UN)
        os.close(self._fd)
        self._fd = None

    def __enter__(self) -> Transaction:
        self.open()
        return self

    def __exit__(self, *exc: object) -> None:
        self.release()


def _remove(path: Path) -> None:
    if path.is_symlink() or not path.is_dir():
        path.unlink(missing_ok=True)
    else:
        shutil.rmtree(path)
