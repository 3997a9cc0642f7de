"""Which figures a set of result folders gets, and writing them: :func:`plot_folders`.

One run gets ``objectives``, ``workloads``, ``centroid_distance`` and ``configuration``; several
runs each get theirs in a subfolder, and together ``overlay_h1_h2``; a sweep gets
``merit_<name>``, ``ratio_<name>`` (with a baseline) and ``against_<grid key>``; a
reproduction gets its report's figures (docs/figures.md).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path

from matplotlib.figure import Figure

from masnet_mj.exceptions import FolderError
from masnet_mj.plots import style
from masnet_mj.plots.configuration import configuration_figure
from masnet_mj.plots.folders import RunData, SweepData, folder_kind
from masnet_mj.plots.run_figures import (
    centroid_distance_figure,
    objectives_figure,
    overlay_figure,
    workloads_figure,
)
from masnet_mj.plots.sweep_figures import sweep_figures


def run_figures(run: RunData) -> dict[str, Figure]:
    """Every figure of one run, by file stem."""
    return {
        "objectives": objectives_figure(run),
        "workloads": workloads_figure(run),
        "centroid_distance": centroid_distance_figure(run),
        "configuration": configuration_figure(run),
    }


def plot_folders(
    folders: Sequence[Path],
    out: Path,
    formats: Sequence[str] = ("png",),
    study_figures: Callable[[Path], dict[str, Figure]] | None = None,
) -> list[Path]:
    """Write the figures of run, sweep and reproduction ``folders`` under ``out``; returns
    the files written.

    Args:
        folders: The result folders.
        out: Where the figures go (one folder's directly, several folders' in
            ``NN-<name>/`` subfolders, with the runs' overlay beside them).
        formats: File formats.
        study_figures: Draws a reproduction folder's figures (the command line passes
            :func:`masnet_mj.reproduce.report.plot_study`, a layer above the plots).

    Raises:
        FolderError: A folder is none of these (checked for all before plotting), or a
            reproduction without ``study_figures``.
    """
    kinds = [folder_kind(Path(folder)) for folder in folders]
    for folder, kind in zip(folders, kinds, strict=True):
        if kind == "study" and study_figures is None:
            raise FolderError(f"{folder}: a reproduction folder; draw it with masnet-mj plot")
    alone = len(folders) == 1
    written: list[Path] = []
    runs = []
    for index, (folder, kind) in enumerate(zip(folders, kinds, strict=True)):
        target = out if alone else out / f"{index:02d}-{Path(folder).resolve().name}"
        if kind == "run":
            run = RunData(Path(folder))
            runs.append(run)
            figures = run_figures(run)
        elif kind == "study" and study_figures is not None:
            figures = study_figures(Path(folder))
        else:
            figures = sweep_figures(SweepData(Path(folder)))
        for stem, fig in figures.items():
            written += style.save(fig, target, stem, formats)
    if len(runs) > 1:
        written += style.save(overlay_figure(runs), out, "overlay_h1_h2", formats)
    return written


__all__ = ["plot_folders", "run_figures"]
