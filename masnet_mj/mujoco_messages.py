"""MuJoCo's warning messages, kept per run instead of in ``MUJOCO_LOG.TXT``.

MuJoCo has one warning hook per process (``mju_user_warning``), called in the thread that
raised the warning. It is installed once, when the first world is built (not at import), and
hands each message to the innermost :func:`captured` block of the calling thread: a run opens
one around each of its ticks, so runs in other threads, earlier runs in this process and
pool workers never take its messages, and every run keeps its own. A message raised outside
any block (a world built and stepped by hand) is dropped rather than written to a log file in
the working directory.
"""

from __future__ import annotations

import contextlib
import functools
import threading
from collections.abc import Iterator

import mujoco

#: The most messages one run keeps (a diverging run may raise one per physics step).
MAX_MESSAGES = 20

_blocks = threading.local()  # per thread: the open blocks' message lists, innermost last


def _open_blocks() -> list[list[str]]:
    blocks: list[list[str]] | None = getattr(_blocks, "lists", None)
    if blocks is None:
        blocks = _blocks.lists = []
    return blocks


def _keep(text: str) -> None:
    blocks = _open_blocks()
    if blocks and len(blocks[-1]) < MAX_MESSAGES:
        blocks[-1].append(text)


@functools.cache
def install() -> None:
    """Install the process's warning hook (once; later calls do nothing)."""
    mujoco.set_mju_user_warning(_keep)


@contextlib.contextmanager
def captured(messages: list[str]) -> Iterator[list[str]]:
    """Append the messages MuJoCo raises in this thread within the block to ``messages``.

    Args:
        messages: The run's list; it keeps at most :data:`MAX_MESSAGES` in all.
    """
    install()
    blocks = _open_blocks()
    blocks.append(messages)
    try:
        yield messages
    finally:
        blocks.pop()


__all__ = ["MAX_MESSAGES", "captured", "install"]
