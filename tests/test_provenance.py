"""Scenarios by name, and what a run folder says of where its result came from."""

from __future__ import annotations

import json

import numpy as np
import pytest

from masnet_mj.cli import main
from masnet_mj.scenario import load_scenario, resolve_scenario, scenario_toml, shipped
from masnet_mj.scenario.loader import scenario_from_dict

WALL_CLOCK = ("wall_time_s", "safety_solve_ms_mean", "scenario_file", "provenance")


def test_shipped_scenarios_are_found_by_name(capsys):
    names = shipped()
    assert {"paper-static-cvt", "paper-static-consensus", "paper-dynamic-consensus"} <= set(names)
    assert resolve_scenario("paper-static-cvt") == names["paper-static-cvt"]
    assert main(["scenarios"]) == 0
    listing = capsys.readouterr().out.splitlines()
    assert any(line.startswith("paper-static-cvt ") and "Algorithm 1" in line for line in listing)


def test_a_name_that_is_neither_lists_the_available_ones(capsys):
    assert main(["run", "paper-static-lloyd"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("masnet-mj: paper-static-lloyd: neither a file nor a shipped scenario.")
    assert "Available: lossy-consensus, neutralize-corner, neutralize-plumes, " in err
    assert err.count("\n") == 1


@pytest.mark.parametrize("name", sorted(shipped()))
def test_the_written_scenario_reads_back_equal(name):
    import tomllib

    scenario = load_scenario(shipped()[name], ["sensors.noise_std=0.01", "seed=4"])
    again = scenario_from_dict(tomllib.loads(scenario_toml(scenario)), source=scenario.path)
    assert again == scenario


def test_a_run_folder_reproduces_its_run(tmp_path, capsys):
    first, second = tmp_path / "first", tmp_path / "second"
    args = ["--duration", "1", "--set", "robots.count=8", "--seed", "3"]
    assert main(["run", "paper-dynamic-consensus", "--out", str(first), *args]) == 0
    assert main(["run", str(first / "scenario.toml"), "--out", str(second)]) == 0
    a = json.loads((first / "summary.json").read_text())
    b = json.loads((second / "summary.json").read_text())
    assert {k: v for k, v in a.items() if k not in WALL_CLOCK} == {
        k: v for k, v in b.items() if k not in WALL_CLOCK
    }
    record = a["provenance"]
    assert record["overrides"] == ["--set robots.count=8", "--seed 3", "--duration 1.0"]
    assert record["version"] and record["python"]
    assert b["provenance"]["overrides"] == []


def test_trajectories_hold_every_tick(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["run", "paper-static-consensus", "--out", str(out), "--duration", "0.5"]) == 0
    with np.load(out / "trajectories.npz") as z:
        assert z["positions"].shape == (26, 12, 2) and z["positions"].dtype == np.float32
        assert z["targets"].shape == (26, 12, 2) and z["modes"].shape == (26, 12)
        assert z["sources"].shape == (26, 4, 2) and z["t"][-1] == 0.5
        assert z["eternal_links"].shape[1] == 2 and list(z["sensors_grid"]) == [100, 100]
        summary = json.loads((out / "summary.json").read_text())
        np.testing.assert_allclose(z["positions"][-1], summary["positions_final"], atol=1e-6)
