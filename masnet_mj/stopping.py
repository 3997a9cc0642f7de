"""Signals that stop a run: SIGINT (Ctrl-C), SIGTERM (``kill``, ``timeout``, schedulers), SIGHUP.

During a run the first of them asks the loop to stop at the end of the current tick, so that
the results so far are complete and consistent; a second SIGINT stops it at once (the results
so far are still returned). While files are written, every signal waits until they are.
Handlers can only be installed from the main thread; elsewhere these do nothing.
"""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterator
from typing import Any

#: The signals that end a run with its results written.
STOP_SIGNALS = tuple(
    getattr(signal, name) for name in ("SIGINT", "SIGTERM", "SIGHUP") if hasattr(signal, name)
)


def exit_status(signum: int) -> int:
    """The shell's status for a process ended by ``signum``: 128 + signum (130 for SIGINT)."""
    return 128 + int(signum)


class StopRequest:
    """Turns the first stop signal into a request to stop at the end of the current tick.

    Attributes:
        signum: The first signal received, or None.
    """

    def __init__(self) -> None:
        self.signum: int | None = None
        self._previous: dict[int, Any] = {}
        if threading.current_thread() is threading.main_thread():
            for signum in STOP_SIGNALS:
                self._previous[signum] = signal.signal(signum, self._handle)

    @property
    def requested(self) -> bool:
        return self.signum is not None

    def _handle(self, signum: int, frame: Any) -> None:
        if self.signum is None:
            self.signum = signum
            return
        if signum == signal.SIGINT:  # a second Ctrl-C: stop now
            raise KeyboardInterrupt

    def release(self) -> None:
        """Put the previous handlers back."""
        for signum, previous in self._previous.items():
            signal.signal(signum, previous)
        self._previous = {}


@contextlib.contextmanager
def deferred() -> Iterator[list[int]]:
    """Hold every stop signal until the block ends (files being written); yields those seen.

    The caller decides what the held signals mean (an exit status) once the block is done.
    """
    seen: list[int] = []
    previous: dict[int, Any] = {}
    if threading.current_thread() is threading.main_thread():
        for signum in STOP_SIGNALS:
            previous[signum] = signal.signal(signum, lambda s, f: seen.append(s))
    try:
        yield seen
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)


class Interrupted(KeyboardInterrupt):
    """A stop signal outside a run (loading, building): nothing ran, nothing to write.

    Attributes:
        signum: The signal.
    """

    def __init__(self, signum: int) -> None:
        super().__init__(signum)
        self.signum = signum


@contextlib.contextmanager
def raising() -> Iterator[None]:
    """SIGTERM and SIGHUP raise :class:`Interrupted`, as SIGINT raises KeyboardInterrupt.

    Python's default for them is to die at once, with no ``finally`` run: a recording without
    its footer, a folder without its files. Inside this block a run (which installs its own
    handlers) and file writing (:func:`deferred`) still take precedence.
    """

    def handle(signum: int, frame: Any) -> None:
        raise Interrupted(signum)

    previous: dict[int, Any] = {}
    if threading.current_thread() is threading.main_thread():
        for signum in STOP_SIGNALS:
            if signum != signal.SIGINT:
                previous[signum] = signal.signal(signum, handle)
    try:
        yield
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)
