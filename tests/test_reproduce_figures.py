"""The reproduction's per-claim figures: quantities named, criterion lines, counts in integers."""

from __future__ import annotations

import numpy as np
import pytest

from masnet_mj.plots import RunData
from masnet_mj.reproduce import VARIANTS, judge, paper_tasks, run_study
from masnet_mj.reproduce.measures import mode_switch_rate
from masnet_mj.reproduce.report import CRITERIA, claim_figure

SEEDS = 2


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    """Every variant over two seeds, 1 s each; the claims judged on them."""
    out = tmp_path_factory.mktemp("study")
    run_study(paper_tasks(SEEDS, 1.0), out, jobs=1)
    runs = {
        v: [RunData(out / "runs" / f"{v}__seed{s:04d}") for s in range(SEEDS)] for v in VARIANTS
    }
    claims = {claim.key: claim for claim in judge(runs)}
    return runs, claims


def _panels(claims, key):
    fig = claim_figure(claims[key], SEEDS)
    return {ax.get_ylabel(): ax for ax in fig.axes}


def test_every_criterion_line_names_a_quantity_its_claim_measures(study):
    _, claims = study
    assert set(CRITERIA) <= set(claims)
    for key, lines in CRITERIA.items():
        assert set(lines) <= set(claims[key].values), key


def test_every_axis_names_its_quantity_not_only_its_unit(study):
    _, claims = study
    for key in claims:
        for label in _panels(claims, key):
            assert not label.startswith("["), (key, label)
    assert set(_panels(claims, "C1")) == {"final distance to centroid [m]"}
    assert "H2 tail mean (imbalance) consensus / CVT" in _panels(claims, "C3")


@pytest.mark.parametrize(
    ("key", "label", "value"),
    [
        ("C1", "final distance to centroid [m]", 0.01),
        ("C6", "final configurations apart [m]", 0.02),
        ("C6", "wall time exact / discrete", 1.0),
        ("C7", "tail speed complete / BA", 2.0),
        ("C5", "fewest robots at a source", 2.0),
    ],
)
def test_the_criterion_is_a_line_inside_the_axis(study, key, label, value):
    _, claims = study
    ax = _panels(claims, key)[label]
    (line,) = [c for c in ax.collections if c.get_linestyle()[0][1] is not None]
    segments = line.get_segments()
    assert [float(s[0][1]) for s in segments] == [value]
    low, high = ax.get_ylim()
    assert low < value < high
    (legend_text,) = [t.get_text() for t in ax.get_legend().get_texts()]
    assert legend_text.startswith(f"{key}")


def test_counts_have_integer_ticks(study):
    _, claims = study
    for key, label in (("C2", "idle robots (CVT)"), ("C5", "most robots at a source")):
        ticks = _panels(claims, key)[label].get_yticks()
        assert len(ticks) >= 2 and np.all(ticks == np.round(ticks)), (key, ticks)


def test_c7_shows_the_mode_switches_that_decide_it(study):
    runs, claims = study
    ax = _panels(claims, "C7")["mode switches [1/(robot s)]"]
    labels = [t.get_text() for t in ax.get_xticklabels()]
    assert labels == ["mode switches BA [1/(robot s)]", "mode switches complete [1/(robot s)]"]
    for points, variant in zip(ax.collections, ("consensus", "complete-graph"), strict=True):
        expected = [
            mode_switch_rate(r.trajectories["t"], r.trajectories["modes"]) for r in runs[variant]
        ]
        np.testing.assert_allclose(sorted(np.asarray(points.get_offsets())[:, 1]), sorted(expected))


def test_fig2_carries_c1s_line(study):
    from masnet_mj.plots import centroid_distance_figure

    runs, _ = study
    ax = centroid_distance_figure(runs["cvt"][0], CRITERIA["C1"]["final distance to centroid [m]"])
    ax = ax.axes[0]
    (line,) = [ln for ln in ax.get_lines() if ln.get_label() == "C1: < 0.01 m"]
    assert list(line.get_ydata()) == [0.01, 0.01]
    low, high = ax.get_ylim()
    assert low < 0.01 < high and ax.get_yscale() == "log"
