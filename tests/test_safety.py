"""The safety keys of a scenario, and what the layer does over whole runs: without it the
robots touch, with it they never do, and consensus still balances the workload."""

from __future__ import annotations

import textwrap
from pathlib import Path
from typing import Any

import pytest
from safety_cases import HULL_DIAMETER, SCENARIOS, SEED, SHIPPED, run_summary

from masnet_mj import cli
from masnet_mj.exceptions import ScenarioError
from masnet_mj.scenario import load_scenario, scenario_from_dict

# --------------------------------------------------------------------------------------------
# Scenario keys.


def write_scenario(tmp_path: Path, safety_table: str, extra: str = "") -> Path:
    path = tmp_path / "bad.toml"
    path.write_text(textwrap.dedent(f"[safety]\n{safety_table}\n{extra}"), encoding="utf-8")
    return path


def test_safety_defaults() -> None:
    config = scenario_from_dict({}).safety
    assert (config.mode, config.max_speed, config.min_distance) == ("none", 0.1, 0.005)


@pytest.mark.parametrize(
    ("table", "extra", "message"),
    [
        ('mode = "mpc"', "", "safety.mode: unknown value 'mpc'. Available: none, mink"),
        ("max_speed = 0", "", "safety.max_speed: must be positive, got 0.0"),
        ("max_speed = nan", "", "safety.max_speed: must be finite, got nan"),
        ('max_speed = "fast"', "", "safety.max_speed: must be a number, got a string"),
        ("min_distance = -0.01", "", "safety.min_distance: must be non-negative, got -0.01"),
        (
            "speed = 0.1",
            "",
            "safety.speed: unknown key. Available keys: mode, max_speed, min_distance, coupling",
        ),
        (
            'mode = "mink"',
            "[control]\nkd = 0.0",
            "control.kd: must be positive with safety.mode = 'mink'",
        ),
    ],
)
def test_bad_safety_key_names_file_key_and_reason(
    tmp_path: Path, table: str, extra: str, message: str
) -> None:
    path = write_scenario(tmp_path, table, extra)
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    assert str(info.value) == f"{path}: {message}"


def test_bad_safety_override_exits_2_with_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "out"
    status = cli.main(
        [
            "run",
            str(SCENARIOS / "paper-static-cvt.toml"),
            "--out",
            str(out),
            "--set",
            "safety.min_distance=-1",
        ]
    )
    assert status == 2
    assert capsys.readouterr().err == (
        "masnet-mj: --set: safety.min_distance: must be non-negative, got -1.0\n"
    )
    assert not out.exists()


# --------------------------------------------------------------------------------------------
# Whole runs.


@pytest.fixture(scope="module")
def consensus_mink() -> dict[str, Any]:
    return run_summary("paper-static-consensus.toml", "safety.mode=mink")


@pytest.fixture(scope="module")
def cvt_mink() -> dict[str, Any]:
    return run_summary("paper-static-cvt.toml", "safety.mode=mink")


@pytest.mark.parametrize("path", SHIPPED, ids=[p.stem for p in SHIPPED])
def test_shipped_scenarios_use_mink(path: Path) -> None:
    assert load_scenario(path).safety.mode == "mink"


def test_robots_touch_without_safety() -> None:
    # The packed start sends every robot off at once: they collide within the first seconds.
    summary = run_summary("paper-static-consensus.toml", "safety.mode=none", duration=10.0)
    assert summary["robot_contacts"] > 0 or summary["min_pair_distance"] < HULL_DIAMETER


def test_mink_keeps_robots_apart_over_the_whole_run(consensus_mink: dict[str, Any]) -> None:
    min_distance = load_scenario(SCENARIOS / "paper-static-consensus.toml").safety.min_distance
    assert consensus_mink["safety"] == "mink"
    assert consensus_mink["robot_contacts"] == 0
    assert consensus_mink["min_pair_distance"] >= HULL_DIAMETER + min_distance - 5e-4


def test_cvt_converges_with_mink(cvt_mink: dict[str, Any]) -> None:
    assert cvt_mink["robot_contacts"] == 0
    assert cvt_mink["mean_centroid_distance_final"] < 0.005


def test_consensus_h2_at_most_a_quarter_of_cvt_with_mink(
    consensus_mink: dict[str, Any], cvt_mink: dict[str, Any]
) -> None:
    assert consensus_mink["seed"] == cvt_mink["seed"] == SEED
    assert consensus_mink["h2_tail_mean"] <= 0.25 * cvt_mink["h2_tail_mean"]
