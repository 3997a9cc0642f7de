"""The versions in use: masnet-mj's, its libraries', and the ranges it was tested with.

The tested ranges live in one place, ``pyproject.toml``'s ``dependencies``; this module reads
them back from the installed package's metadata rather than repeating them, so a check and
the install that pip made cannot disagree. Nothing here imports the libraries themselves:
versions come from their distributions' metadata, so asking for them is cheap and works even
where a library would fail to import (a release too new for masnet-mj).
"""

from __future__ import annotations

import platform
from importlib import metadata

from packaging.requirements import InvalidRequirement, Requirement
from packaging.specifiers import SpecifierSet
from packaging.version import InvalidVersion, Version

from masnet_mj.exceptions import DependencyError

#: The distribution's name on PyPI.
DISTRIBUTION = "masnet-mj"

#: The libraries ``masnet-mj --version`` and ``summary.json``'s provenance name, in this order.
REPORTED = ("mujoco", "mink", "rerun-sdk", "numpy", "scipy")


def installed(name: str) -> str | None:
    """The installed version of distribution ``name``, or None if it is not installed."""
    try:
        return metadata.version(name)
    except metadata.PackageNotFoundError:
        return None


def in_use() -> dict[str, str | None]:
    """masnet-mj's version, Python's and the :data:`REPORTED` libraries', by name."""
    return {
        DISTRIBUTION: installed(DISTRIBUTION) or "unknown",
        "python": platform.python_version(),
        **{name: installed(name) for name in REPORTED},
    }


def version_text() -> str:
    """What ``masnet-mj --version`` prints: masnet-mj's version, then a line per library."""
    lines = [f"{name} {version or 'not installed'}" for name, version in in_use().items()]
    return "\n".join(lines[:1] + [f"  {line}" for line in lines[1:]])


def supported(name: str) -> SpecifierSet | None:
    """The range of ``name`` that masnet-mj declares (and was tested with).

    Returns:
        The specifier of ``name`` in the installed masnet-mj's requirements (its extras'
        markers ignored), or None where masnet-mj is not installed (code run from a checkout
        that was never installed) or does not require ``name``.
    """
    try:
        requirements = metadata.requires(DISTRIBUTION) or []
    except metadata.PackageNotFoundError:
        return None
    for line in requirements:
        try:
            requirement = Requirement(line)
        except InvalidRequirement:  # not ours to judge
            continue
        if requirement.name == name:
            return requirement.specifier
    return None


def check_supported(name: str, flag: str) -> None:
    """Raise unless the installed ``name`` lies in the range masnet-mj supports.

    Args:
        name: The distribution (``"rerun-sdk"``).
        flag: What needs it, for the message (``"--rrd"``, ``"masnet-mj view"``).

    Raises:
        DependencyError: ``name`` is missing, or installed at a version outside the range;
            the message says which versions are supported and how to get one.
    """
    specifier = supported(name)
    version = installed(name)
    wanted = f"{name}{specifier}" if specifier else name
    if version is None:
        raise DependencyError(
            f"{flag}: needs {wanted}, which is not installed: pip install '{wanted}'"
        )
    if specifier is None:
        return
    try:
        ok = specifier.contains(Version(version), prereleases=True)
    except InvalidVersion:
        ok = False
    if not ok:
        raise DependencyError(
            f"{flag}: {name} {version} is installed; masnet-mj supports {name} {specifier} "
            f"(the versions it is tested with): pip install '{wanted}'"
        )


__all__ = [
    "DISTRIBUTION",
    "REPORTED",
    "check_supported",
    "in_use",
    "installed",
    "supported",
    "version_text",
]
