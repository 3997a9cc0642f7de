"""Sweep figures: log axes where values span decades, words for what a box cannot show."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np
import pytest
from matplotlib.colors import to_rgba

from masnet_mj.plots import SweepData, sweep_figures
from masnet_mj.plots.sweep_figures import MEDIAN, MERITS

SEEDS = range(4)


def _write(path: Path, rows: list[dict]) -> None:
    with open(path, "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)


@pytest.fixture(scope="module")
def sweep(tmp_path_factory) -> SweepData:
    """CVT and consensus over a grid key: H2 a decade and a half apart, no contacts at all."""
    root = tmp_path_factory.mktemp("sweep")
    rows, paired = [], []
    for scenario, h2 in (("cvt", 0.02), ("consensus", 0.0008)):
        for gain in (0.5, 0.8):
            for seed in SEEDS:
                value = h2 * (1 + 0.1 * seed) * gain
                rows.append({"run_id": f"{scenario}-{gain}-{seed}", "scenario": scenario,
                             "policy.encroach_gain": gain, "seed": seed, "status": "complete",
                             "h2_tail_mean": value, "robot_contacts": 0,
                             "wall_time_s": 1.0 + seed})  # fmt: skip
                if scenario == "consensus":
                    for metric, ratio in (("h2_tail_mean", value / 0.02), ("robot_contacts", "")):
                        paired.append({"scenario": scenario, "policy.encroach_gain": gain,
                                       "seed": seed, "metric": metric, "ratio": ratio})  # fmt: skip
    _write(root / "runs.csv", rows)
    _write(root / "paired.csv", paired)
    return SweepData(root)


@pytest.fixture(scope="module")
def figures(sweep):
    return sweep_figures(sweep)


def _points(ax) -> list[np.ndarray]:
    return [np.asarray(c.get_offsets())[:, 1] for c in ax.collections]


def test_h2_is_on_a_log_axis_that_holds_every_seed(figures):
    ax = figures["merit_h2_tail_mean"].axes[0]
    assert ax.get_yscale() == "log"
    low, high = ax.get_ylim()
    values = np.concatenate(_points(ax))
    assert low <= values.min() and values.max() <= high
    # Consensus's boxes are not squashed at the bottom: on the log axis they take as much
    # height as CVT's (each spans a factor of 1.3 over its seeds).
    assert math.log(high / low) < 3 * math.log(values.max() / values.min())


def test_titles_are_words_not_keys(figures):
    for stem, fig in figures.items():
        title = fig.axes[0].get_title() or fig.get_suptitle()
        assert "_" not in title, (stem, title)
    assert figures["merit_h2_tail_mean"].axes[0].get_title() == (
        f"{MERITS['h2_tail_mean'].title}, over seeds"
    )


def test_a_metric_zero_in_every_run_says_so_instead_of_an_axis(figures):
    ax = figures["merit_robot_contacts"].axes[0]
    assert [t.get_text() for t in ax.texts] == [f"all zero ({4 * len(SEEDS)} runs)"]
    assert len(ax.get_yticks()) == 0 and len(ax.collections) == 0  # no axis, no points
    against = figures["against_policy.encroach_gain"]
    (panel,) = [a for a in against.axes if a.get_title() == MERITS["robot_contacts"].title]
    assert [t.get_text() for t in panel.texts] == ["all zero"]
    assert panel.get_xlim() == (0.5, 0.8)


def test_a_ratio_that_is_zero_over_zero_on_every_seed_gets_no_figure(figures):
    assert "ratio_robot_contacts" not in figures
    ax = figures["ratio_h2_tail_mean"].axes[0]
    assert ax.get_yscale() == "log"
    assert any(list(line.get_ydata()) == [1.0, 1.0] for line in ax.get_lines())


def test_the_median_line_is_in_no_groups_colour(figures):
    ax = figures["merit_h2_tail_mean"].axes[0]
    point_colours = {tuple(to_rgba(c.get_facecolor()[0])) for c in ax.collections}
    assert len(point_colours) == 4  # one colour per group
    medians = [line for line in ax.get_lines() if line.get_linewidth() == MEDIAN["linewidth"]]
    assert len(medians) == 4
    assert {to_rgba(line.get_color()) for line in medians} == {to_rgba("k")}
    assert to_rgba("k") not in point_colours
