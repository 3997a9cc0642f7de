"""``masnet-mj plot``: real images of the expected size with the expected panels."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import matplotlib.image
import pytest

from masnet_mj.cli import main
from masnet_mj.plots import (
    RunData,
    SweepData,
    configuration_figure,
    objectives_figure,
    overlay_figure,
    style,
    sweep_figures,
    workloads_figure,
)


@pytest.fixture(scope="module")
def runs(tmp_path_factory) -> dict[str, Path]:
    """Two short runs (1 s) of the static CVT and consensus scenarios."""
    root = tmp_path_factory.mktemp("runs")
    folders = {}
    for name in ("paper-static-cvt", "paper-dynamic-consensus"):
        folders[name] = root / name
        assert main(["run", name, "--duration", "1", "--out", str(folders[name])]) == 0
    return folders


@pytest.fixture(scope="module")
def sweep(runs, tmp_path_factory) -> Path:
    """A sweep folder by the sweep's output contract, made of the two runs twice (two seeds)."""
    root = tmp_path_factory.mktemp("sweep")
    rows, paired = [], []
    for gain in (0.5, 0.8):
        for seed, (name, folder) in enumerate(runs.items()):
            summary = json.loads((folder / "summary.json").read_text())
            scalars = {k: v for k, v in summary.items() if isinstance(v, int | float)}
            scalars.pop("seed")
            rows.append(
                {
                    "run_id": f"{name}-{gain}-{seed}",
                    "scenario": "s",
                    "policy.encroach_gain": gain,
                    "seed": seed,
                    "status": "complete",
                    "reason": "",
                    "folder": str(folder),
                }
                | scalars
            )
            paired.append(
                {
                    "scenario": "s",
                    "policy.encroach_gain": gain,
                    "seed": seed,
                    "metric": "h2_tail_mean",
                    "value": 1.0,
                    "baseline_value": 2.0,
                    "ratio": 0.5 + 0.1 * seed,
                }
            )
    for file, table in (("runs.csv", rows), ("paired.csv", paired)):
        with open(root / file, "w", newline="") as handle:
            writer = csv.DictWriter(handle, fieldnames=list(table[0]))
            writer.writeheader()
            writer.writerows(table)
    return root


def _plot(args, capsys):
    code = main(["plot", *map(str, args)])
    out, err = capsys.readouterr()
    return code, out, err


def test_one_run_writes_four_png_figures_of_the_figure_size(runs, tmp_path, capsys):
    code, out, _ = _plot(
        [runs["paper-static-cvt"], "--out", tmp_path, "--format", "png,svg"], capsys
    )
    assert code == 0
    assert out == f"wrote 8 figures to {tmp_path}\n"
    for stem, (w, h) in {
        "objectives": style.WIDE,
        "workloads": style.PANEL,
        "centroid_distance": style.PANEL,
        "configuration": style.SQUARE,
    }.items():
        image = matplotlib.image.imread(tmp_path / f"{stem}.png")
        assert image.shape[:2] == (round(h * style.DPI), round(w * style.DPI))
        assert (tmp_path / f"{stem}.svg").read_text().lstrip().startswith("<?xml")


def test_objectives_are_on_log_axes_with_units(runs):
    fig = objectives_figure(RunData(runs["paper-static-cvt"]))
    assert [ax.get_yscale() for ax in fig.axes] == ["log", "log"]
    assert [ax.get_xlabel() for ax in fig.axes] == ["time t [s]", "time t [s]"]
    assert fig.axes[0].get_ylabel() == "H1 [density · m⁴]"
    assert fig.axes[1].get_title() == "H2: workload imbalance"


def test_workloads_have_one_line_per_robot(runs):
    fig = workloads_figure(RunData(runs["paper-static-cvt"]))
    assert len(fig.axes[0].get_lines()) == 12


def test_configuration_shows_every_cell_path_and_link(runs):
    run = RunData(runs["paper-dynamic-consensus"])
    fig = configuration_figure(run)
    ax = fig.axes[0]
    links = len(run.trajectories["eternal_links"])
    assert links > 0
    # 12 cells + 12 robot paths + 4 source paths + the eternal links
    assert len(ax.get_lines()) == 12 + 12 + 4 + links
    assert ax.get_xlabel() == "x [m]" and ax.get_xlim() == (0.0, 1.0)
    assert ax.get_title().startswith("Final configuration at t = 1.0 s")


def test_several_runs_are_overlaid(runs, tmp_path, capsys):
    code, _, _ = _plot([*runs.values(), "--out", tmp_path], capsys)
    assert code == 0
    assert (tmp_path / "overlay_h1_h2.png").is_file()
    assert (tmp_path / "01-paper-dynamic-consensus" / "configuration.png").is_file()
    fig = overlay_figure([RunData(p) for p in runs.values()])
    assert [len(ax.get_lines()) for ax in fig.axes] == [2, 2]


def test_sweep_gets_distributions_ratios_and_grid_key(sweep, tmp_path, capsys):
    figures = sweep_figures(SweepData(sweep))
    assert {"merit_h2_tail_mean", "ratio_h2_tail_mean", "against_policy.encroach_gain"} <= set(
        figures
    )
    ratio_ax = figures["ratio_h2_tail_mean"].axes[0]
    assert [t.get_text() for t in ratio_ax.get_xticklabels()] == [
        "s\npolicy.encroach_gain=0.5",
        "s\npolicy.encroach_gain=0.8",
    ]
    assert figures["against_policy.encroach_gain"].axes[0].get_xlabel() == "policy.encroach_gain"
    code, _, _ = _plot([sweep, "--out", tmp_path], capsys)
    assert code == 0
    assert matplotlib.image.imread(tmp_path / "merit_h1_tail_mean.png").ndim == 3


def test_quantities_of_different_units_get_a_panel_and_an_axis_each():
    from masnet_mj.plots.panels import quantity_panels_figure

    quantities = {
        "apart [m]": [1e-4, 2e-4, 3e-4],
        "wall time exact / discrete": [28.0, 31.0],
        "speed BA [m/s]": [0.007, 0.0072],
        "speed complete [m/s]": [0.016, 0.017, 0.018],
    }
    fig = quantity_panels_figure(quantities, "C6: per-seed values")
    # Each axis names its quantity (or what its quantities share), with the unit.
    assert [ax.get_ylabel() for ax in fig.axes] == [
        "apart [m]",
        "wall time exact / discrete",
        "speed [m/s]",
    ]
    # Metres on their own scale, not squashed under a ratio of ~30.
    assert fig.axes[0].get_ylim()[1] < 1e-3
    assert fig.axes[1].get_ylim()[0] > 1.0
    # One unit, one axis: both speeds side by side, each with its own seeds' points.
    speeds = fig.axes[2]
    labels = [t.get_text() for t in speeds.get_xticklabels()]
    assert labels == ["speed BA [m/s]", "speed complete [m/s]"]
    assert [len(ax.collections) for ax in fig.axes] == [1, 1, 2]


def test_a_folder_that_is_neither_is_one_line_exit_2(tmp_path, capsys):
    code, _out, err = _plot([tmp_path, "--out", tmp_path / "figs"], capsys)
    assert code == 2
    assert err == (
        f"masnet-mj: {tmp_path}: neither a run folder (summary.json), a sweep folder "
        "(runs.csv) nor a reproduction folder (runs/<variant>__seed<NNNN>/)\n"
    )
    assert not (tmp_path / "figs").exists()


def test_unknown_format_is_one_line_exit_2(runs, tmp_path, capsys):
    code, _, err = _plot([runs["paper-static-cvt"], "--out", tmp_path, "--format", "jpg"], capsys)
    assert code == 2
    assert err == "masnet-mj: --format: unknown format 'jpg'. Available: png, svg, pdf\n"
