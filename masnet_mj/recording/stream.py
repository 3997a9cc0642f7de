"""Where a recording goes: a ``.rrd`` file, a live viewer, or both; and the scenario text."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import rerun as rr
import rerun.blueprint as rrb

from masnet_mj.exceptions import OutputError

APPLICATION_ID = "masnet-mj"


def open_stream(
    *,
    rrd: Path | None = None,
    spawn: bool = False,
    name: str = "",
    layout: rrb.Blueprint | None = None,
) -> rr.RecordingStream:
    """A recording stream to a file, a live viewer, or both.

    Args:
        rrd: Save the recording to this file (its folder is created).
        spawn: Start a viewer and stream to it.
        name: The recording's name, shown by the viewer.
        layout: The default blueprint stored with the recording.

    Raises:
        OutputError: If the file cannot be opened.
    """
    rec = rr.RecordingStream(APPLICATION_ID)
    # Only the two simulation timelines: wall-clock log time would differ between identical runs.
    rec.set_log_time_enabled(False)
    rec.set_log_tick_enabled(False)
    sinks: list[rr.FileSink | rr.GrpcSink] = []
    if spawn:
        rec.spawn(connect=False)
        sinks.append(rr.GrpcSink())
    if rrd is not None:
        try:
            rrd.parent.mkdir(parents=True, exist_ok=True)
            sinks.append(rr.FileSink(str(rrd)))
        except (OSError, ValueError) as exc:
            raise OutputError(f"{rrd}: cannot be written ({exc})") from None
    if sinks:
        try:
            rec.set_sinks(*sinks, default_blueprint=layout)
        except RuntimeError as exc:  # Rerun's own words: "Failed to encode LogMsg: ..."
            raise OutputError(f"--rrd {rrd}: cannot be written ({_reason(exc)})") from None
    if name:
        rec.send_recording_name(name)
    return rec


def _reason(exc: BaseException) -> str:
    """The last clause of Rerun's message (``... Failed to write: No space left on device``)."""
    text = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
    return text.rsplit(": ", 1)[-1].split(" (os error")[0]


def scenario_document(path: str, overrides: Sequence[str] = ()) -> str:
    """The scenario file's text, followed by the command-line overrides as TOML comments."""
    try:
        text = Path(path).read_text(encoding="utf-8")
    except OSError:
        text = f"# {path} (not readable)\n"
    if overrides:
        text += "\n# Command-line overrides applied on top of this file:\n"
        text += "".join(f"#   {item}\n" for item in overrides)
    return text
