"""Exceptions raised by masnet-mj. Everything derives from :class:`MasnetError`."""

from __future__ import annotations


class MasnetError(Exception):
    """Base class of every error that masnet-mj raises on purpose."""


class ScenarioError(MasnetError):
    """A scenario file, or a ``--set`` override, is missing, malformed or invalid.

    Args:
        source: The file the value came from, or ``"--set"``.
        key: Dotted path of the offending key (``"sensors.grid"``); empty for file-level errors.
        reason: Why the value is rejected, in a few words.
        related: The other keys a cross-key check read; the loader names one of them when
            only it came from ``--set``.
    """

    def __init__(self, source: str, key: str, reason: str, related: tuple[str, ...] = ()) -> None:
        self.source = source
        self.key = key
        self.reason = reason
        #: Other keys whose values the check combined with ``key``'s (a cross-key check).
        self.related = related
        where = f"{source}: {key}" if key else source
        super().__init__(f"{where}: {reason}")


class OutputError(MasnetError):
    """An output path (``--out``, ``--rrd``) cannot be written."""


class PolicyError(MasnetError):
    """A policy name is unknown or already registered, or the class it names does not load
    (``"package.module:ClassName"``, an installed plug-in's entry point)."""


class FolderError(MasnetError):
    """A folder given to a command that reads results is neither a run nor a sweep."""


class DependencyError(MasnetError):
    """A library a command needs is missing, or at a version masnet-mj does not support."""


class SimulationError(MasnetError):
    """A simulation's step API used out of order (``step()`` before ``reset()`` or after the
    run is done)."""
