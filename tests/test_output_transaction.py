"""A folder written as a transaction: one writer, staged files, a commit a crash cannot split."""

from __future__ import annotations

import multiprocessing
import os
from pathlib import Path

import pytest

from masnet_mj.exceptions import OutputError
from masnet_mj.output import STAGING, FolderBusy, Transaction
from masnet_mj.output.transaction import MARKER

RESULTS = ("summary.json", "metrics.csv", "extra.txt")


def _previous(folder: Path) -> dict[str, str]:
    folder.mkdir(parents=True, exist_ok=True)
    files = {"summary.json": "old summary", "metrics.csv": "old rows", "extra.txt": "old"}
    for name, text in files.items():
        (folder / name).write_text(text)
    (folder / "notes.md").write_text("the user's own file")
    return files | {"notes.md": "the user's own file"}


def _contents(folder: Path) -> dict[str, str]:
    return {p.name: p.read_text() for p in folder.iterdir() if p.is_file()}


def _hold(folder: str, ready: object, release: object) -> None:
    with Transaction(Path(folder)):
        ready.set()  # type: ignore[attr-defined]
        release.wait(30)  # type: ignore[attr-defined]


def test_a_second_writer_is_refused_while_the_first_holds_the_folder(tmp_path):
    context = multiprocessing.get_context("spawn")
    ready, release = context.Event(), context.Event()
    holder = context.Process(target=_hold, args=(str(tmp_path / "out"), ready, release))
    holder.start()
    try:
        assert ready.wait(60)
        with pytest.raises(FolderBusy) as caught:
            Transaction(tmp_path / "out").open()
        assert (
            str(caught.value)
            == f"--out {tmp_path / 'out'}: another masnet-mj is writing this folder"
        )
    finally:
        release.set()
        holder.join(60)
    with Transaction(tmp_path / "out"):  # the holder is gone: the lock went with it
        pass


def test_an_uncommitted_transaction_leaves_the_previous_files(tmp_path):
    before = _previous(tmp_path / "out")
    with Transaction(tmp_path / "out", results=RESULTS) as transaction:
        (transaction.staging / "summary.json").write_text("new summary")
    assert _contents(tmp_path / "out") == before
    assert not (tmp_path / "out" / STAGING).exists()


def test_a_commit_replaces_the_results_and_keeps_other_files(tmp_path):
    before = _previous(tmp_path / "out")
    with Transaction(tmp_path / "out", results=RESULTS) as transaction:
        for name in ("summary.json", "metrics.csv"):
            (transaction.staging / name).write_text(f"new {name}")
        transaction.commit(["summary.json", "metrics.csv"])
    after = _contents(tmp_path / "out")
    # extra.txt was a result the new commit does not have: the old one must not stay beside it
    assert after == {
        "summary.json": "new summary.json",
        "metrics.csv": "new metrics.csv",
        "notes.md": before["notes.md"],
    }
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == sorted(after)


def test_a_dead_writers_staging_is_dropped_by_the_next(tmp_path):
    before = _previous(tmp_path / "out")
    staging = tmp_path / "out" / STAGING
    staging.mkdir()
    (staging / "summary.json").write_text("half a run")  # killed before its commit
    with Transaction(tmp_path / "out", results=RESULTS) as transaction:
        assert sorted(p.name for p in transaction.staging.iterdir()) == []
    assert _contents(tmp_path / "out") == before


@pytest.mark.parametrize("moved", [0, 1])
def test_a_commit_cut_short_is_finished_by_the_next_writer(tmp_path, monkeypatch, moved):
    _previous(tmp_path / "out")
    calls = []
    real = os.replace

    def crash_after(src, dst):
        if Path(src).name != f".{MARKER}.tmp":
            if len(calls) == moved:
                raise KeyboardInterrupt  # SIGKILL, as far as the folder can tell
            calls.append(dst)
        real(src, dst)

    transaction = Transaction(tmp_path / "out", results=RESULTS)
    transaction.open()
    for name in ("summary.json", "metrics.csv"):
        (transaction.staging / name).write_text(f"new {name}")
    monkeypatch.setattr(os, "replace", crash_after)
    with pytest.raises(KeyboardInterrupt):
        transaction.commit(["summary.json", "metrics.csv"])
    monkeypatch.setattr(os, "replace", real)
    # the folder claims no run while the commit is cut short ...
    assert not (tmp_path / "out" / "summary.json").exists()
    os.close(transaction._fd)  # the dead writer's lock goes with its process
    # ... and the next writer finishes it: the new run, whole
    with Transaction(tmp_path / "out", results=RESULTS):
        pass
    after = _contents(tmp_path / "out")
    assert after["summary.json"] == "new summary.json" and after["metrics.csv"] == "new metrics.csv"
    assert "extra.txt" not in after and not (tmp_path / "out" / STAGING).exists()


def test_a_folder_that_cannot_be_created_is_one_line(tmp_path):
    (tmp_path / "file").write_text("")
    with pytest.raises(
        OutputError, match=r"^--out .*/file/out: cannot be written \(Not a directory\)$"
    ):
        Transaction(tmp_path / "file" / "out").open()
