"""Strict formats: every file parses with a strict parser; a run's pair of files is consistent."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

from masnet_mj.cli import main
from masnet_mj.output import csv_cell, json_text, strict
from masnet_mj.output.run_folder import RESULT_FILES

SCENARIO = Path(__file__).resolve().parent.parent / "scenarios" / "paper-static-cvt.toml"


def _reject(constant: str) -> None:
    raise ValueError(constant)


def test_non_finite_numbers_are_null_in_json():
    document = {"a": math.inf, "b": [1.0, math.nan, {"c": -math.inf}], "d": 2}
    assert strict(document) == {"a": None, "b": [1.0, None, {"c": None}], "d": 2}
    assert json.loads(json_text(document), parse_constant=_reject)["a"] is None


def test_non_finite_numbers_are_empty_csv_cells():
    assert [csv_cell(v) for v in (0.1, 3, math.inf, math.nan)] == ["0.1", "3", "", ""]


def test_a_single_robot_writes_strict_json(tmp_path, capsys):
    out = tmp_path / "out"
    code = main(
        ["run", str(SCENARIO), "--out", str(out), "--duration", "0.2", "--set", "robots.count=1"]
    )
    assert code == 0
    summary = json.loads((out / "summary.json").read_text(), parse_constant=_reject)
    assert summary["min_pair_distance"] is None and summary["status"] == "complete"
    rows = list(csv.DictReader((out / "metrics.csv").open()))
    assert rows[0]["min_pair_distance"] == "" and len(rows) == 11


def test_metrics_rows_equal_the_summary_and_the_partial_file_is_gone(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["run", str(SCENARIO), "--out", str(out), "--duration", "1"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    rows = list(csv.DictReader((out / "metrics.csv").open()))
    assert len(rows) == 51 and float(rows[-1]["h2"]) == summary["h2_final"]
    assert float(rows[-1]["workload_03"]) == summary["workloads_final"][3]
    assert sorted(p.name for p in out.iterdir()) == sorted(RESULT_FILES)


def test_a_new_run_leaves_the_previous_run_whole_until_it_commits(tmp_path, capsys):
    from masnet_mj.output import STAGING, RunFolder

    out = tmp_path / "out"
    assert main(["run", str(SCENARIO), "--out", str(out), "--duration", "0.1"]) == 0
    before = {name: (out / name).read_bytes() for name in RESULT_FILES}
    from masnet_mj.scenario import load_scenario
    from masnet_mj.simulation import Simulation

    # a second run starts (and could be killed here): its files are staged, the old ones stay
    folder = RunFolder(out)
    folder.begin(Simulation(load_scenario(SCENARIO)).info)
    assert {name: (out / name).read_bytes() for name in RESULT_FILES} == before
    assert (out / STAGING / "metrics.partial.csv").exists()  # its header comes with row one
    folder.release()
    assert sorted(p.name for p in out.iterdir()) == sorted(RESULT_FILES)
