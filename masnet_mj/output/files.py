"""Files written atomically, in strict formats: JSON without NaN/Infinity, CSV with empty cells.

Every failed write becomes one line (:func:`write_error`, :func:`writing`): a full disk
(ENOSPC, EDQUOT), a read-only (EROFS) or failing (EIO) file system, a file too large (EFBIG),
a folder removed under the writer; never a traceback.

Each file is written beside its final name and renamed into place, so a folder never holds a
half-written file. A value that is not finite (``min_pair_distance`` of a single robot, the
figures of a diverged run) is ``null`` in JSON and an empty cell in CSV: strict parsers accept
both.
"""

from __future__ import annotations

import contextlib
import errno
import json
import math
import os
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import IO, Any

from masnet_mj.exceptions import OutputError

#: The errors of a disk that cannot take a write: full (ENOSPC, EDQUOT), read-only (EROFS),
#: failing (EIO), or a file too large for it (EFBIG).
DISK_ERRORS = frozenset({errno.ENOSPC, errno.EDQUOT, errno.EROFS, errno.EIO, errno.EFBIG})


def write_error(exc: OSError, where: str) -> str:
    """The one line that reports a failed write: ``WHERE: cannot be written (REASON)``."""
    reason = exc.strerror or type(exc).__name__
    return f"{where}: cannot be written ({reason})"


@contextlib.contextmanager
def writing(where: str) -> Iterator[None]:
    """Turn an OSError in the block into :class:`OutputError` with :func:`write_error`'s line.

    Args:
        where: What is written, as messages name it (``"--out out/x"``, ``"runs.csv"``).
    """
    try:
        yield
    except OSError as exc:
        raise OutputError(write_error(exc, where)) from None


def strict(value: Any) -> Any:
    """``value`` with every non-finite float replaced by None, recursively."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: strict(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [strict(v) for v in value]
    return value


def json_text(document: Any) -> str:
    """Strict JSON: non-finite numbers are null."""
    return json.dumps(strict(document), indent=2, allow_nan=False) + "\n"


def csv_cell(value: float | int) -> str:
    """A CSV cell: the exact repr of a finite number, empty for NaN or infinity."""
    if isinstance(value, float) and not math.isfinite(value):
        return ""
    return repr(value)


def write_atomic(path: Path, write: Callable[[IO[str]], None] | str) -> None:
    """Write ``path`` through a temporary file in the same folder and a rename.

    Args:
        path: The final file.
        write: The text, or a function that writes it to the open file (for long files).
    """
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8", newline="") as handle:
            if isinstance(write, str):
                handle.write(write)
            else:
                write(handle)
        # mkstemp makes the file private (0600); give it the mode an ordinary write would.
        os.chmod(tmp, ordinary_mode())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def ordinary_mode() -> int:
    """The mode ``open(path, "w")`` would give a new file (0644 under the usual umask).

    :func:`tempfile.mkstemp` makes its files private (0600); renamed into place they keep it.
    """
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask
