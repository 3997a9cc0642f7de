"""``masnet-mj reproduce``: seven claims with computed verdicts, and the figures they link."""

from __future__ import annotations

import re

import matplotlib.image
import pytest

from masnet_mj.cli import main
from masnet_mj.reproduce import VARIANTS, Task, paper_tasks, run_study
from masnet_mj.reproduce.report import CLAIM_FIGURES

VERDICTS = ("reproduced", "partly", "not reproduced")


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    out = tmp_path_factory.mktemp("study")
    code = main(
        ["reproduce", "--seeds", "0-1", "--duration", "2", "--jobs", "2", "--out", str(out)]
    )
    assert code == 0
    return out


def test_report_has_seven_claims_with_computed_verdicts(study):
    text = (study / "report.md").read_text()
    rows = [line for line in text.splitlines() if re.match(r"\| C\d \|", line)]
    assert [row.split(" | ")[0] for row in rows] == [f"| C{k}" for k in range(1, 8)]
    for row in rows:
        verdict = row.rstrip(" |").rsplit("**", 2)[-2]
        assert verdict in VERDICTS
    assert "2 seeds (0 to 1) of each variant, 2 s each" in text


def test_every_linked_figure_is_a_png(study):
    text = (study / "report.md").read_text()
    for stems in CLAIM_FIGURES.values():
        for stem in stems:
            assert f"(figures/{stem}.png)" in text
            assert matplotlib.image.imread(study / "figures" / f"{stem}.png").ndim == 3


def test_each_variant_and_seed_has_its_run_folder(study):
    for variant in VARIANTS:
        for seed in (0, 1):
            assert (study / "runs" / f"{variant}__seed{seed:04d}" / "summary.json").is_file()


def test_a_finished_run_is_not_run_again(study):
    task = Task("cvt", 0, 2.0)
    summary = study / "runs" / task.folder_name / "summary.json"
    before = summary.stat().st_mtime_ns
    (again,) = run_study([task], study, jobs=1)
    assert summary.stat().st_mtime_ns == before
    assert again["seed"] == 0


def test_tasks_cover_every_variant_and_seed():
    tasks = paper_tasks(3, 1.0)
    assert len(tasks) == 3 * len(VARIANTS)
    assert tasks[0].overrides() == ["--seed 0", "--duration 1.0"]
    assert Task("cvt-exact", 7).folder_name == "cvt-exact__seed0007"


def test_a_bad_seeds_spec_is_the_sweeps_one_line_exit_2(tmp_path, capsys):
    assert main(["reproduce", "--seeds", "4-2", "--out", str(tmp_path / "study")]) == 2
    assert capsys.readouterr().err == "masnet-mj: --seeds: '4-2' is a reversed range\n"
    assert not (tmp_path / "study").exists()


def test_the_ray_backend_gives_the_local_summaries(tmp_path):
    pytest.importorskip("ray")
    tasks = paper_tasks(seeds=1, duration=0.5)[:2]
    wall = ("wall_time_s", "safety_solve_ms_mean", "scenario_file", "provenance")
    local = run_study(tasks, tmp_path / "local", jobs=1)
    remote = run_study(tasks, tmp_path / "ray", jobs=2, backend="ray")
    assert [{k: v for k, v in s.items() if k not in wall} for s in local] == [
        {k: v for k, v in s.items() if k not in wall} for s in remote
    ]
