"""Output confined to its folder; every path tried before the run; colliding names apart."""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest

from masnet_mj.cli import main
from masnet_mj.output.run_folder import RESULT_FILES

SCENARIO = Path(__file__).resolve().parent.parent / "scenarios" / "paper-static-cvt.toml"


def _run(args, capsys):
    code = main([str(a) for a in args])
    out, err = capsys.readouterr()
    return code, out, err


def _tree(root: Path) -> set[str]:
    return {str(p.relative_to(root)) for p in root.rglob("*")}


@pytest.mark.parametrize("name", ["../../escaped", "/tmp/abs", "..", ".", "", ".hidden", "a/b"])
def test_hostile_names_are_one_line_and_write_nothing(tmp_path, monkeypatch, capsys, name):
    work = tmp_path / "a" / "b"
    work.mkdir(parents=True)
    monkeypatch.chdir(work)
    code, stdout, err = _run(["run", SCENARIO, "--set", f"name={json.dumps(name)}"], capsys)
    assert code == 2 and stdout == ""
    assert err.count("\n") == 1 and err.startswith("masnet-mj: --set: name: must be a plain name")
    assert _tree(tmp_path) == {"a", "a/b"}


def test_default_folder_is_under_out_of_the_working_directory(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    code, _, _ = _run(["run", SCENARIO, "--duration", "0.1", "--set", "name=ok.1_-x"], capsys)
    assert code == 0
    folder = "out/ok.1_-x"
    assert _tree(tmp_path) == {"out", folder} | {f"{folder}/{name}" for name in RESULT_FILES}


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--rrd", "{scenario}"], "--rrd {scenario}: is the scenario file"),
        (
            ["--rrd", "{out}/summary.json"],
            "--rrd {out}/summary.json: is one of the run's own files",
        ),
        (["--rrd", "{out}/metrics.csv"], "--rrd {out}/metrics.csv: is one of the run's own files"),
        (["--rrd", "{out}"], "--rrd {out}: is a folder"),
        (
            ["--rrd", "{tmp}/x\x00y.rrd"],
            "--rrd {tmp}/x\x00y.rrd: cannot be written (contains a NUL byte)",
        ),
        (["--rrd", "{tmp}/" + "n" * 300 + ".rrd"], "cannot be written (name too long)"),
    ],
)
def test_bad_recording_paths_fail_before_the_run(tmp_path, capsys, extra, message):
    scenario = tmp_path / "s.toml"
    scenario.write_text(SCENARIO.read_text())
    out = tmp_path / "out"
    out.mkdir()
    fill = {"scenario": scenario, "out": out, "tmp": tmp_path}
    args = ["run", scenario, "--out", out, "--duration", "0.1"] + [a.format(**fill) for a in extra]
    before = scenario.read_text()
    code, stdout, err = _run(args, capsys)
    assert code == 2 and stdout == "" and err.count("\n") == 1
    assert message.format(**fill) in err
    assert scenario.read_text() == before and _tree(out) == set()


@pytest.mark.parametrize(
    ("out", "message"),
    [
        ("{scenario}", "--out {scenario}: is the scenario file"),
        ("{tmp}/o\x00ut", "--out {tmp}/o\x00ut: cannot be written (contains a NUL byte)"),
        ("{tmp}/" + "d" * 300, "cannot be written (name too long)"),
        ("/proc/x", "--out /proc/x: cannot be written"),
    ],
)
def test_bad_output_folders_fail_before_the_run(tmp_path, capsys, out, message):
    scenario = tmp_path / "s.toml"
    scenario.write_text(SCENARIO.read_text())
    fill = {"scenario": scenario, "tmp": tmp_path}
    code, stdout, err = _run(["run", scenario, "--out", out.format(**fill)], capsys)
    assert code == 2 and stdout == "" and err.count("\n") == 1
    assert message.format(**fill) in err
    assert _tree(tmp_path) == {"s.toml"}


def test_probing_an_output_leaves_no_folder_behind(tmp_path, capsys):
    deep = tmp_path / "x" / "y" / "z"
    code, _, _ = _run(["run", SCENARIO, "--out", deep, "--set", "robots.count=-1"], capsys)
    assert code == 2 and not (tmp_path / "x").exists()


def test_compare_gives_colliding_names_their_own_folders(tmp_path, capsys):
    out = tmp_path / "cmp"
    code, stdout, _ = _run(
        ["compare", SCENARIO, SCENARIO, SCENARIO, "--out", out, "--duration", "0.1"], capsys
    )
    assert code == 0 and stdout.count("paper-static-cvt") >= 3
    assert sorted(p.name for p in out.iterdir()) == [
        "paper-static-cvt",
        "paper-static-cvt-2",
        "paper-static-cvt-3",
    ]


def test_a_full_disk_at_the_end_is_one_line_and_the_previous_run_stays(
    tmp_path, capsys, monkeypatch
):
    from masnet_mj.output import run_folder

    out = tmp_path / "out"
    assert _run(["run", SCENARIO, "--out", out, "--duration", "0.1"], capsys)[0] == 0
    before = {name: (out / name).read_bytes() for name in RESULT_FILES}

    def full(path, write):
        raise OSError(28, os.strerror(28))

    monkeypatch.setattr(run_folder, "write_atomic", full)
    command = ["run", SCENARIO, "--out", out, "--duration", "0.2"]
    code, stdout, err = _run([*command, "--replace"], capsys)
    assert code == 2
    assert "paper-static-cvt: ran 0.20 s" in stdout and "wrote" not in stdout
    assert err == f"masnet-mj: --out {out}: cannot be written (No space left on device)\n"
    # the previous run's files, untouched; nothing of the failed run (no staging folder)
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    # Without --replace the run went to a new folder, out-2: nothing is left of it either.
    code, stdout, err = _run(command, capsys)
    second = out.with_name("out-2")
    assert code == 2 and err == (
        f"masnet-mj: --out {second}: cannot be written (No space left on device)\n"
    )
    assert not second.exists()
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before


def test_a_recording_in_a_folder_yet_to_be_made_is_written(tmp_path, capsys):
    rrd = tmp_path / "a" / "b" / "run.rrd"
    code, _, err = _run(
        ["run", SCENARIO, "--out", tmp_path / "out", "--duration", "0.1", "--rrd", rrd], capsys
    )
    assert code == 0, err
    assert sorted(p.name for p in rrd.parent.iterdir()) == ["run.rrd"]
