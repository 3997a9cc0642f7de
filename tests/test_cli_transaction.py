"""A run folder is a transaction for every command: one writer, the previous run kept whole."""

from __future__ import annotations

import json
import signal
from pathlib import Path

import pytest

from masnet_mj.cli import main
from masnet_mj.output import STAGING, Transaction
from masnet_mj.output.run_folder import RESULT_FILES

SCENARIO = Path(__file__).resolve().parent.parent / "scenarios" / "paper-static-cvt.toml"


def _run(args, capsys):
    code = main([str(a) for a in args])
    out, err = capsys.readouterr()
    return code, out, err


def _files(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in folder.iterdir()}


@pytest.fixture
def previous(tmp_path, capsys) -> Path:
    """A folder holding a complete run."""
    out = tmp_path / "out"
    assert _run(["run", SCENARIO, "--out", out, "--duration", "0.1"], capsys)[0] == 0
    return out


@pytest.mark.parametrize(
    ("command", "held"),
    [
        (["run", SCENARIO, "--out", "{out}", "--duration", "0.1"], "out"),
        # compare writes OUT/<name>/: the held folder is one of them
        (["compare", SCENARIO, "--out", "{parent}", "--duration", "0.1"], "paper-static-cvt"),
        # a sweep locks its own folder
        (["sweep", SCENARIO, "--seeds", "0", "--out", "{out}", "--duration", "0.1"], "out"),
    ],
)
def test_a_second_writer_gets_one_line_and_status_2(tmp_path, capsys, previous, command, held):
    before = _files(previous)
    holder = Transaction(tmp_path / held)
    holder.open(stage=False)
    try:
        fill = {"out": previous, "parent": tmp_path}
        code, stdout, err = _run([str(a).format(**fill) for a in command], capsys)
    finally:
        holder.release()
    assert code == 2 and stdout == "" and err.count("\n") == 1
    assert err.endswith(": another masnet-mj is writing this folder\n")
    assert _files(previous) == before


@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGINT])
def test_a_stop_before_the_first_tick_keeps_the_previous_run(previous, capsys, monkeypatch, signum):
    from masnet_mj import simulation, stopping

    before = _files(previous)

    def stopped(*args, **kwargs):
        raise stopping.Interrupted(signum) if signum != signal.SIGINT else KeyboardInterrupt

    monkeypatch.setattr(simulation.Simulation, "__init__", stopped)
    code, _, err = _run(["run", SCENARIO, "--out", previous, "--duration", "0.2"], capsys)
    assert code == 128 + signum and err == "masnet-mj: interrupted\n"
    assert _files(previous) == before  # no staging folder either


def test_rerunning_a_folders_scenario_keeps_the_file(previous, capsys, monkeypatch):
    scenario = previous / "scenario.toml"
    before = _files(previous)
    code, _, err = _run(["run", scenario, "--out", previous], capsys)
    assert code == 0, err
    # the input is not rewritten, and the rerun is the same run (determinism)
    after = _files(previous)
    assert after["scenario.toml"] == before["scenario.toml"]
    assert after["metrics.csv"] == before["metrics.csv"]


def test_the_readmes_rerun_recipe_reruns_in_place(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert _run(["run", SCENARIO, "--duration", "0.1"], capsys)[0] == 0
    folder = Path("out") / "paper-static-cvt"
    before = _files(folder)
    code, _, err = _run(["run", folder / "scenario.toml"], capsys)  # no --out: the same folder
    assert code == 0, err
    assert _files(folder)["scenario.toml"] == before["scenario.toml"]
    assert sorted(_files(folder)) == sorted(before)


@pytest.mark.parametrize(
    "extra", [["--set", "robots.count=4"], ["--seed", "7"], ["--duration", "0.3"]]
)
def test_rerunning_a_folders_scenario_with_changes_goes_to_a_new_folder(previous, capsys, extra):
    # The folder holds another run than this one: it is kept, input file included.
    scenario = previous / "scenario.toml"
    before = _files(previous)
    code, _stdout, err = _run(["run", scenario, "--out", previous, *extra], capsys)
    assert code == 0, err
    assert _files(previous) == before
    beside = previous.with_name("out-2")
    assert sorted(p.name for p in beside.iterdir()) == sorted(RESULT_FILES)


@pytest.mark.parametrize(
    "extra", [["--set", "robots.count=4"], ["--seed", "7"], ["--duration", "0.3"]]
)
def test_replacing_a_folders_scenario_with_changes_is_refused(previous, capsys, extra):
    scenario = previous / "scenario.toml"
    before = _files(previous)
    code, stdout, err = _run(["run", scenario, "--out", previous, "--replace", *extra], capsys)
    assert code == 2 and stdout == ""
    assert err == (
        f"masnet-mj: --out {previous}: holds the scenario file being run ({scenario}), which "
        "this run's overrides would rewrite; give another --out\n"
    )
    assert _files(previous) == before
    assert not previous.with_name("out-2").exists()


def test_a_dead_runs_staging_is_cleaned_by_the_next_run(previous, capsys):
    (previous / STAGING).mkdir()
    (previous / STAGING / "metrics.partial.csv").write_text("t,h1\n0.0,1.0\n")
    assert _run(["run", SCENARIO, "--out", previous, "--duration", "0.1"], capsys)[0] == 0
    assert sorted(_files(previous)) == sorted(RESULT_FILES)


def test_run_says_what_it_wrote_and_what_it_replaced(previous, capsys):
    code, stdout, _ = _run(["run", SCENARIO, "--out", previous, "--duration", "0.1"], capsys)
    assert code == 0
    lines = stdout.splitlines()
    assert (
        f"  wrote {previous}/: summary.json, metrics.csv, scenario.toml, trajectories.npz" in lines
    )
    assert f"  replaced the earlier run in {previous}, of the same scenario" in lines
    code, stdout, _ = _run(
        ["run", SCENARIO, "--out", previous, "--duration", "0.2", "--replace"], capsys
    )
    assert (
        f"  replaced the earlier run in {previous}, of another scenario (duration differs)"
        in stdout.splitlines()
    )
    code, stdout, _ = _run(["run", previous / "scenario.toml", "--out", previous], capsys)
    assert code == 0
    assert (
        f"  wrote {previous}/: summary.json, metrics.csv, trajectories.npz (kept its scenario.toml)"
        in stdout.splitlines()
    )


def _summary(folder: Path) -> dict:
    return json.loads((folder / "summary.json").read_text())


def test_an_earlier_different_run_is_kept_and_the_new_one_goes_beside_it(previous, capsys):
    before = _files(previous)
    second = previous.with_name("out-2")
    args = ["run", SCENARIO, "--out", previous, "--duration", "0.1", "--seed", "3"]
    code, stdout, err = _run(args, capsys)
    assert code == 0, err
    assert _files(previous) == before  # the earlier run, untouched
    assert _summary(second)["seed"] == 3
    kept = (
        f"  kept the earlier run in {previous}, of another scenario (seed differs); this run is "
        f"in {second} (--replace replaces it)"
    )
    assert stdout.splitlines().count(kept) == 1
    assert f"  wrote {second}/: summary.json, metrics.csv, scenario.toml, trajectories.npz" in (
        stdout.splitlines()
    )
    # The same run again replaces its own folder, out-2: no out-3.
    code, stdout, _ = _run(args, capsys)
    assert code == 0 and not previous.with_name("out-3").exists()
    assert f"  replaced the earlier run in {second}, of the same scenario" in stdout.splitlines()
    # Yet another run goes to out-3; out and out-2 stay.
    second_files = _files(second)
    code, stdout, _ = _run([*args[:-1], "4"], capsys)
    assert code == 0 and _summary(previous.with_name("out-3"))["seed"] == 4
    assert _files(previous) == before and _files(second) == second_files


def test_replace_replaces_an_earlier_different_run(previous, capsys):
    args = ["run", SCENARIO, "--out", previous, "--duration", "0.1", "--set", "robots.count=4"]
    code, _stdout, _ = _run([*args, "--replace"], capsys)
    assert code == 0 and _summary(previous)["n_robots"] == 4
    assert not previous.with_name("out-2").exists()


def test_a_dead_writers_commit_is_judged_after_it_is_finished(previous, capsys, tmp_path):
    """A staged commit of another run (its marker written) becomes the folder's run when the
    lock is taken: that run, not the one before it, is what a new run is compared with."""
    other = tmp_path / "other"
    assert (
        _run(["run", SCENARIO, "--out", other, "--duration", "0.1", "--seed", "5"], capsys)[0] == 0
    )
    staging = previous / STAGING
    staging.mkdir()
    for name in RESULT_FILES:
        (staging / name).write_bytes((other / name).read_bytes())
    (staging / "COMMIT").write_text("\n".join(RESULT_FILES) + "\n")
    # The same run as the folder held before the dead commit: now another run, so kept.
    code, _stdout, err = _run(["run", SCENARIO, "--out", previous, "--duration", "0.1"], capsys)
    assert code == 0, err
    assert _summary(previous)["seed"] == 5
    assert _summary(previous.with_name("out-2"))["seed"] == 0


def test_a_folder_busy_with_another_writer_is_refused_not_passed_over(previous, capsys, tmp_path):
    holder = Transaction(previous)
    holder.open(stage=False)
    try:
        args = ["run", SCENARIO, "--out", previous, "--duration", "0.1", "--seed", "3"]
        code, _stdout, err = _run(args, capsys)
    finally:
        holder.release()
    assert code == 2 and err.endswith(": another masnet-mj is writing this folder\n")
    assert not previous.with_name("out-2").exists()


def test_compare_keeps_earlier_runs_of_other_scenarios(tmp_path, capsys):
    out = tmp_path / "cmp"
    base = ["compare", SCENARIO, SCENARIO.parent / "paper-static-consensus.toml", "--out", out]
    assert _run([*base, "--duration", "0.1"], capsys)[0] == 0
    before = _files(out / "paper-static-cvt")
    code, stdout, err = _run([*base, "--duration", "0.1", "--seed", "2"], capsys)
    assert code == 0, err
    assert _files(out / "paper-static-cvt") == before
    assert _summary(out / "paper-static-cvt-2")["seed"] == 2
    assert _summary(out / "paper-static-consensus-2")["seed"] == 2
    assert sum(line.startswith("kept the earlier run in ") for line in stdout.splitlines()) == 2
