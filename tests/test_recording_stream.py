"""The recording stream and the scenario document stored with it."""

from __future__ import annotations

from pathlib import Path

import rerun as rr
from rrd_helpers import DYNAMIC, Recording, rrd_verify

from masnet_mj import recording


def test_scenario_document_appends_overrides_as_toml_comments() -> None:
    text = recording.scenario_document(str(DYNAMIC), ["--set a=1", "--seed 3"])
    original = DYNAMIC.read_text(encoding="utf-8")
    assert text == (
        original + "\n# Command-line overrides applied on top of this file:\n"
        "#   --set a=1\n#   --seed 3\n"
    )
    assert recording.scenario_document(str(DYNAMIC)) == original


def test_scenario_document_of_unreadable_file_says_so(tmp_path: Path) -> None:
    path = str(tmp_path / "gone.toml")
    assert recording.scenario_document(path) == f"# {path} (not readable)\n"


def test_open_stream_creates_the_folder_and_writes_a_verifiable_file(tmp_path: Path) -> None:
    rrd = tmp_path / "a" / "b" / "run.rrd"
    rec = recording.open_stream(rrd=rrd, name="test", layout=recording.blueprint())
    rec.log("scenario", rr.TextDocument("hello"), static=True)
    rec.flush()
    rec.disconnect()
    done = rrd_verify(rrd)
    assert done.returncode == 0, done.stdout + done.stderr
    assert "/scenario" in Recording(rrd).static
