"""The configuration figure draws the run's own field at the figure's time, and stays readable."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg

from masnet_mj.cli import main
from masnet_mj.field import density
from masnet_mj.output.trajectories import lattice_axis
from masnet_mj.plots import RunData, configuration_figure
from masnet_mj.plots.configuration import LABEL_LIMIT

#: Four sources of their own amplitudes and widths, moving: the global field.amplitude and
#: field.decay (0.6, 10) are none of them.
OWN_SOURCES = ["sources.amplitudes=[0.3, 0.5, 0.8, 0.95]", "sources.decays=[4.0, 8.0, 16.0, 30.0]"]


def _run(root: Path, name: str, duration: float, *overrides: str) -> Path:
    out = root / name
    args = ["run", name, "--duration", str(duration), "--out", str(out)]
    for item in overrides:
        args += ["--set", item]
    assert main(args) == 0
    return out


@pytest.fixture(scope="module")
def folders(tmp_path_factory) -> dict[str, Path]:
    root = tmp_path_factory.mktemp("configuration")
    return {
        "own": _run(root, "paper-dynamic-consensus", 2.0, *OWN_SOURCES),
        "gas": _run(root, "neutralize-plumes", 10.0),
        "cvt": _run(root, "paper-static-cvt", 0.5),
        "crowd": _run(root, "paper-static-consensus", 0.1, "robots.count=40",
                      "robots.start_box=[[0.0, 0.0], [1.0, 1.0]]"),
    }  # fmt: skip


def _image(fig) -> np.ndarray:
    (image,) = fig.axes[0].get_images()
    return np.asarray(image.get_array(), dtype=float)


def _legend_labels(fig) -> list[str]:
    (legend,) = fig.legends
    return [text.get_text() for text in legend.get_texts()]


def test_each_source_is_drawn_with_its_own_amplitude_and_decay_where_it_ended(folders):
    run = RunData(folders["own"])
    traj = run.trajectories
    assert not np.allclose(traj["sources"][0], traj["sources"][-1])  # the sources moved
    axis = lattice_axis(1.0)
    xx, yy = np.meshgrid(axis, axis)
    points = np.column_stack([xx.ravel(), yy.ravel()])
    expected = density(
        points, traj["sources"][-1].astype(float), np.array([0.3, 0.5, 0.8, 0.95]),
        np.array([4.0, 8.0, 16.0, 30.0]),
    ).reshape(len(axis), len(axis))  # fmt: skip
    drawn = _image(configuration_figure(run))
    # float32 storage: 1e-6 of a density of order 1.
    np.testing.assert_allclose(drawn, expected, atol=1e-5)
    uniform = density(points, traj["sources"][-1].astype(float), np.full(4, 0.6), np.full(4, 10.0))
    assert np.abs(drawn - uniform.reshape(drawn.shape)).max() > 0.2


def test_a_sprayed_gas_is_drawn_as_the_run_left_it_on_the_initial_scale(folders):
    run = RunData(folders["gas"])
    gas = run.metrics["gas_remaining"]
    assert gas[-1] < 0.6 * gas[0]  # the robots removed some
    fig = configuration_figure(run)
    drawn = _image(fig)
    # The lattice samples each 0.01 m gas cell once, at its centre: its mean is the gas's.
    np.testing.assert_allclose(drawn.mean() * 1.0**2, gas[-1], rtol=1e-5)
    assert abs(drawn.mean() - gas[0]) > 0.4 * gas[0]
    # One colour scale from 0 to the larger of the first and last peaks, not stretched to
    # the last field's own range: the cleaner field reads paler.
    (image,) = fig.axes[0].get_images()
    first, last = run.trajectories["field"]
    assert image.norm.vmin == 0.0
    assert image.norm.vmax == pytest.approx(max(first.max(), last.max()), rel=1e-6)
    assert (
        fig.axes[0]
        .get_title()
        .startswith(f"Final configuration at t = {run.metrics['t'][-1]:.1f} s")
    )


def test_the_threshold_is_listed_only_when_its_contour_is_drawn(folders):
    # The paper's field is above s0 = 0.1 everywhere: no contour, no entry.
    cvt = configuration_figure(RunData(folders["cvt"]))
    assert not any(label.startswith("threshold") for label in _legend_labels(cvt))
    assert len(cvt.axes[0].collections) == 2  # the sources and the robots
    # A field that falls below s0 somewhere: its contour and its entry.
    own = configuration_figure(RunData(folders["own"]))
    assert "threshold s0 = 0.1" in _legend_labels(own)
    assert len(own.axes[0].collections) == 3  # the contour, the sources and the robots


def test_the_legend_is_outside_the_arena(folders):
    fig = configuration_figure(RunData(folders["own"]))
    canvas = FigureCanvasAgg(fig)
    canvas.draw()  # the constrained layout places the legend
    renderer = canvas.get_renderer()
    arena = fig.axes[0].get_window_extent(renderer)
    (legend,) = fig.legends
    assert not arena.overlaps(legend.get_window_extent(renderer))


def test_a_crowd_gets_no_ids_and_no_links_and_says_so(folders):
    run = RunData(folders["crowd"])
    assert run.trajectories["positions"].shape[1] == 40 > LABEL_LIMIT
    assert len(run.trajectories["eternal_links"]) > 0
    fig = configuration_figure(run)
    ax = fig.axes[0]
    assert len(ax.texts) == 0
    # 40 cells + 40 paths + 4 source paths: no link lines.
    assert len(ax.get_lines()) == 40 + 40 + 4
    assert f"(ids and eternal links not drawn above {LABEL_LIMIT})" in _legend_labels(fig)
    # Twelve robots keep their ids.
    small = configuration_figure(RunData(folders["own"]))
    assert sorted(t.get_text() for t in small.axes[0].texts) == sorted(map(str, range(12)))


def _without_field(folder: Path, tmp_path: Path) -> RunData:
    copy = tmp_path / folder.name
    copy.mkdir()
    for name in ("summary.json", "metrics.csv", "scenario.toml"):
        (copy / name).write_bytes((folder / name).read_bytes())
    with np.load(folder / "trajectories.npz") as archive:
        kept = {k: archive[k] for k in archive.files if not k.startswith("field")}
    np.savez(copy / "trajectories.npz", **kept)
    return RunData(copy)


def test_an_older_folder_gets_its_analytic_field_recomputed_and_no_gas_it_cannot_tell(
    folders, tmp_path
):
    old = _without_field(folders["own"], tmp_path)
    np.testing.assert_allclose(
        _image(configuration_figure(old)),
        _image(configuration_figure(RunData(folders["own"]))),
        atol=1e-5,
    )
    gas = configuration_figure(_without_field(folders["gas"], tmp_path))
    assert gas.axes[0].get_images() == []
    assert "gas density not recorded in this folder" in [t.get_text() for t in gas.axes[0].texts]


def test_the_folder_keeps_the_field_of_the_first_and_the_last_tick(folders):
    traj = RunData(folders["gas"]).trajectories
    assert traj["field"].shape == (2, 100, 100) and traj["field"].dtype == np.float32
    np.testing.assert_array_equal(traj["field_t"], [traj["t"][0], traj["t"][-1]])
    # Not one field twice: the gas changed between the two.
    assert np.abs(traj["field"][0] - traj["field"][1]).max() > 0.1


def test_an_overflowing_field_is_left_blank_not_drawn_as_a_scale(tmp_path):
    out = tmp_path / "diverged"
    args = ["run", "paper-static-cvt", "--duration", "0.1", "--out", str(out),
            "--set", "field.amplitude=1e308"]  # fmt: skip
    assert main(args) == 3  # diverged: the field overflows
    run = RunData(out)
    assert np.isinf(run.trajectories["field"]).any()
    fig = configuration_figure(run)
    drawn = _image(fig)
    assert np.isnan(drawn).any() and not np.isinf(drawn).any()
    assert np.isfinite(fig.axes[0].get_images()[0].norm.vmax)
