"""A run folder is a transaction for every command: one writer, the previous run kept whole."""

from __future__ import annotations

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
def test_rerunning_a_folders_scenario_with_changes_is_refused(previous, capsys, extra):
    scenario = previous / "scenario.toml"
    before = _files(previous)
    code, stdout, err = _run(["run", scenario, "--out", previous, *extra], capsys)
    assert code == 2 and stdout == ""
    assert err == (
        f"masnet-mj: --out {previous}: holds the scenario file being run ({scenario}), which "
        "this run's overrides would rewrite; give another --out\n"
    )
    assert _files(previous) == before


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
    code, stdout, _ = _run(["run", SCENARIO, "--out", previous, "--duration", "0.2"], capsys)
    assert f"  replaced the earlier run in {previous}, of another scenario" in stdout.splitlines()
    code, stdout, _ = _run(["run", previous / "scenario.toml", "--out", previous], capsys)
    assert code == 0
    assert (
        f"  wrote {previous}/: summary.json, metrics.csv, trajectories.npz (kept its scenario.toml)"
        in stdout.splitlines()
    )
