"""The Python API: run takes a path, a name, a dict or a Scenario; sweep returns runs.csv's rows."""

from __future__ import annotations

import csv
import tomllib
from pathlib import Path

import pytest

import masnet_mj
from masnet_mj.exceptions import ScenarioError
from masnet_mj.scenario import load_scenario, resolve_scenario

ROOT = Path(__file__).resolve().parent.parent
CVT = ROOT / "scenarios" / "paper-static-cvt.toml"


def test_a_name_a_path_a_dict_and_a_scenario_run_the_same():
    by_name = masnet_mj.run("paper-static-cvt", duration=0.2).summary()
    by_path = masnet_mj.run(CVT, duration=0.2).summary()
    by_dict = masnet_mj.run(tomllib.loads(CVT.read_text()), duration=0.2).summary()
    scenario = load_scenario(resolve_scenario("paper-static-cvt"), duration=0.2)
    by_scenario = masnet_mj.run(scenario).summary()
    for other in (by_path, by_dict, by_scenario):
        assert other["h2_tail_mean"] == by_name["h2_tail_mean"]
        assert other["positions_final"] == by_name["positions_final"]


def test_overrides_and_seed_apply_to_a_scenario_object():
    scenario = load_scenario(CVT, duration=0.2)
    result = masnet_mj.run(scenario, seed=4, overrides={"policy.algorithm": "consensus"})
    assert (result.scenario.seed, result.scenario.policy.algorithm) == (4, "consensus")
    same = masnet_mj.run(CVT, seed=4, duration=0.2, overrides=["policy.algorithm=consensus"])
    assert same.summary()["h2_tail_mean"] == result.summary()["h2_tail_mean"]


def test_observers_see_every_tick():
    times = []
    result = masnet_mj.run(
        "paper-static-cvt", duration=0.2, observers=[lambda s: times.append(s.time)]
    )
    assert times == list(result.times)


def test_a_bad_override_is_the_loaders_one_line():
    with pytest.raises(ScenarioError) as err:
        masnet_mj.run({"robots": {"count": 4}}, overrides={"robots.count": 0})
    assert str(err.value) == "--set: robots.count: must be positive, got 0"


def test_sweep_returns_the_rows_of_runs_csv(tmp_path: Path):
    rows = masnet_mj.sweep(
        "paper-static-cvt",
        seeds=[0, 1],
        grid={"policy.algorithm": ["cvt", "consensus"]},
        duration=0.2,
        out=tmp_path,
        jobs=2,
    )
    assert [r["run_id"] for r in rows] == [
        "paper-static-cvt__policy.algorithm=cvt__seed0000",
        "paper-static-cvt__policy.algorithm=cvt__seed0001",
        "paper-static-cvt__policy.algorithm=consensus__seed0000",
        "paper-static-cvt__policy.algorithm=consensus__seed0001",
    ]
    with open(tmp_path / "runs.csv", encoding="utf-8", newline="") as handle:
        table = list(csv.DictReader(handle))
    assert [float(r["h2_tail_mean"]) for r in table] == [r["h2_tail_mean"] for r in rows]
    assert rows[2]["algorithm"] == "consensus" and rows[0]["status"] == "complete"


@pytest.mark.parametrize("given", [0, 1, None, 2.5, b"paper-static-cvt"])
def test_a_scenario_that_is_no_path_is_a_type_error(given, capsys):
    with pytest.raises(TypeError, match=r"^scenario: expected a TOML file, a shipped scenario"):
        masnet_mj.run(given)
    with pytest.raises(TypeError, match=r"^load_scenario: path must be a str or a path, got "):
        load_scenario(given)
    assert capsys.readouterr() == ("", "")  # stdin untouched, stdout still open


def test_overrides_take_a_whole_table_as_the_cli_does():
    from masnet_mj.api import resolve

    table = resolve("paper-static-cvt", overrides={"policy": {"algorithm": "consensus"}})
    dotted = resolve("paper-static-cvt", overrides={"policy.algorithm": "consensus"})
    cli = load_scenario(resolve_scenario("paper-static-cvt"), ["policy={algorithm='consensus'}"])
    assert table == dotted == cli and table.policy.algorithm == "consensus"
