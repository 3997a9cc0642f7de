"""``masnet-mj reproduce`` and ``plot``: the sweep's --seeds grammar, a progress bar, plotting a
reproduction folder, the default --out."""

from __future__ import annotations

import io
import re

import matplotlib.image
import pytest

from masnet_mj.cli import main
from masnet_mj.experiments.spec import parse_seeds
from masnet_mj.reproduce import VARIANTS, Task, paper_tasks, run_study
from masnet_mj.reproduce.report import CLAIM_FIGURES, seeds_text


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    """Seeds 3 and 5 (a list, not 0 .. N - 1), 0.3 s each."""
    out = tmp_path_factory.mktemp("study") / "study"
    args = ["reproduce", "--seeds", "3,5", "--duration", "0.3", "--jobs", "1", "--out", str(out)]
    assert main(args) == 0
    return out


@pytest.mark.parametrize("spec", ["5", "0-4", "0,3,5", "0-2,7"])
def test_reproduce_takes_the_seeds_the_sweep_takes(spec):
    tasks = paper_tasks(parse_seeds(spec))
    assert sorted({t.seed for t in tasks}) == sorted(parse_seeds(spec))
    assert len(tasks) == len(VARIANTS) * len(parse_seeds(spec))
    # "5" is seed 5, as for the sweep; not seeds 0 to 4.
    assert {t.seed for t in paper_tasks(parse_seeds("5"))} == {5}


def test_the_study_runs_the_seeds_given_and_says_which(study):
    names = sorted(p.name for p in (study / "runs").iterdir())
    assert names == sorted(f"{v}__seed{s:04d}" for v in VARIANTS for s in (3, 5))
    text = (study / "report.md").read_text()
    assert "2 seeds (3, 5) of each variant, 0.3 s each" in text
    assert "The run-level figures show seed 3" in text
    assert seeds_text([0, 1, 2]) == "3 seeds (0 to 2)"


def test_plot_of_a_reproduction_writes_its_figures_beside_it_by_default(study, capsys):
    figures = study / "figures"
    for png in figures.glob("*.png"):
        png.unlink()
    assert main(["plot", str(study)]) == 0
    assert capsys.readouterr().out == (
        f"wrote {sum(map(len, CLAIM_FIGURES.values()))} figures to {figures}\n"
    )
    for stems in CLAIM_FIGURES.values():
        for stem in stems:
            assert matplotlib.image.imread(figures / f"{stem}.png").ndim == 3


def test_plot_of_a_run_defaults_to_its_figures_folder(study, capsys):
    run = study / "runs" / "cvt__seed0003"
    assert main(["plot", str(run)]) == 0
    assert capsys.readouterr().out == f"wrote 4 figures to {run / 'figures'}\n"
    assert (run / "figures" / "configuration.png").is_file()


def test_a_reproduction_missing_a_variant_is_one_line_exit_2(study, tmp_path, capsys):
    partial = tmp_path / "partial"
    (partial / "runs").mkdir(parents=True)
    source = study / "runs" / "cvt__seed0003"
    target = partial / "runs" / source.name
    target.mkdir()
    for file in source.iterdir():
        if file.is_file():
            (target / file.name).write_bytes(file.read_bytes())
    assert main(["plot", str(partial), "--out", str(tmp_path / "figs")]) == 2
    assert capsys.readouterr().err == (
        f"masnet-mj: {partial}: not a reproduction with a finished run of every variant "
        f"({', '.join(VARIANTS)}) for some seed\n"
    )


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_the_study_shows_a_progress_bar_with_the_time_left(tmp_path, monkeypatch):
    terminal = _Terminal()
    monkeypatch.setattr("sys.stderr", terminal)
    run_study([Task("cvt", 0, 0.1), Task("cvt", 1, 0.1)], tmp_path, jobs=1, progress=True)
    shown = terminal.getvalue()
    assert "reproduce: 100%" in shown and "2/2" in shown
    # tqdm's [elapsed<remaining, rate]: the time left is there.
    assert re.search(r"\[\d\d:\d\d<\d\d:\d\d, ", shown)
