"""The workloads figure: a colour per robot for any number of robots, a scale that shows them."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from matplotlib.colors import to_rgba
from scipy.spatial.distance import pdist

from masnet_mj.cli import main
from masnet_mj.plots import RunData, workloads_figure
from masnet_mj.plots.run_figures import LEGEND_LIMIT, robot_colours


@pytest.fixture(scope="module")
def folders(tmp_path_factory) -> dict[str, Path]:
    root = tmp_path_factory.mktemp("run_figures")
    made = {}
    for key, name, duration, extra in (
        ("cvt", "paper-static-cvt", 1.0, []),
        ("gas", "neutralize-plumes", 1.0, []),
        (
            "crowd",
            "paper-static-consensus",
            0.1,
            ["--set", "robots.count=40", "--set", "robots.start_box=[[0, 0], [1, 1]]"],
        ),
    ):
        made[key] = root / key
        args = ["run", name, "--duration", str(duration), "--out", str(made[key]), *extra]
        assert main(args) == 0
    return made


def _line_colours(ax, count: int) -> list[tuple[float, ...]]:
    return [to_rgba(line.get_color()) for line in ax.get_lines()[:count]]


@pytest.mark.parametrize("n", [1, 9, 10, 11, 12, 20, 21, 100, 1000])
def test_every_robot_gets_its_own_colour(n):
    colours = np.array(robot_colours(n))[:, :3]
    assert len(colours) == n
    gaps = pdist(colours, "chebyshev") if n > 1 else [1.0]
    # Up to 20 robots the colours are apart by a visible step in some channel (a legend tells
    # them; tab20's closest pair differs by 0.075); beyond, distinct along the colour bar.
    assert min(gaps) > (0.07 if n <= LEGEND_LIMIT else 0.0)


def test_twelve_robots_have_twelve_colours_a_legend_and_a_log_axis(folders):
    run = RunData(folders["cvt"])
    fig = workloads_figure(run)
    ax = fig.axes[0]
    colours = _line_colours(ax, 12)
    assert len(set(colours)) == 12  # robot 10 is not robot 0's colour
    (legend,) = fig.legends
    assert [t.get_text() for t in legend.get_texts()] == [f"robot {i}" for i in range(12)]
    assert ax.get_yscale() == "log"
    loads = run.workloads()
    # The axis holds the smallest and the largest workload: the spread is on the figure.
    low, high = ax.get_ylim()
    assert low <= loads.min() and high >= loads.max()
    assert loads.max() / loads.min() > 100  # decades, which a linear axis squashed at 0


def test_zero_workloads_stay_on_the_axis(folders):
    run = RunData(folders["gas"])
    loads = run.workloads()
    assert (loads == 0).any() and (loads > 0).any()
    ax = workloads_figure(run).axes[0]
    assert ax.get_yscale() == "symlog"
    assert ax.get_ylim()[0] <= 0.0
    assert "(linear below" in ax.get_ylabel()


def test_a_crowd_gets_a_colour_bar_and_its_median_instead_of_a_legend(folders):
    run = RunData(folders["crowd"])
    fig = workloads_figure(run)
    ax, bar = fig.axes
    assert bar.get_ylabel() == "robot id"
    assert len(set(_line_colours(ax, 40))) == 40
    median = ax.get_lines()[40]
    assert median.get_label() == "median"
    np.testing.assert_allclose(median.get_ydata(), np.median(run.workloads(), axis=1))
    assert fig.legends == []


def test_an_overlay_of_twelve_runs_gives_each_its_colour(folders):
    from masnet_mj.plots import overlay_figure

    runs = [RunData(folders["cvt"])] * 12
    for ax in overlay_figure(runs).axes:
        assert len(set(_line_colours(ax, 12))) == 12
