"""What produced a run: the package, its git commit, its libraries' versions, the overrides."""

from __future__ import annotations

import functools
import platform
import subprocess
from collections.abc import Sequence
from importlib import metadata
from pathlib import Path
from typing import Any

from masnet_mj import versions


@functools.cache
def _code() -> dict[str, Any]:
    try:
        version = metadata.version("masnet-mj")
    except metadata.PackageNotFoundError:
        version = "unknown"
    root = Path(__file__).resolve().parents[2]
    commit, dirty = None, None
    if (root / ".git").exists():  # run from a checkout, not an installed wheel
        try:
            commit = subprocess.run(
                ["git", "-C", str(root), "rev-parse", "HEAD"],
                capture_output=True,
                text=True,
                timeout=10,
                check=True,
            ).stdout.strip()
            status = subprocess.run(
                ["git", "-C", str(root), "status", "--porcelain", "--untracked-files=no"],
                capture_output=True,
                text=True,
                timeout=10,
                check=True,
            ).stdout
            dirty = bool(status.strip())
        except (OSError, subprocess.SubprocessError):
            commit, dirty = None, None
    libraries = versions.in_use()
    return {
        "version": version,
        "git_commit": commit,
        "git_dirty": dirty,
        "python": platform.python_version(),
        # The libraries' versions, so that a run can be matched with the tested set.
        "libraries": {name: libraries[name] for name in versions.REPORTED},
    }


def provenance(overrides: Sequence[str] = ()) -> dict[str, Any]:
    """The ``provenance`` entry of ``summary.json``.

    Args:
        overrides: The command-line overrides as typed (``--set KEY=VALUE``, ``--seed N``).
    """
    return {**_code(), "overrides": list(overrides)}
