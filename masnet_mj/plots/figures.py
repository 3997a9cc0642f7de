"""Which figures a set of result folders gets, and writing them: :func:`plot_folders`.

One run gets ``objectives``, ``workloads``, ``centroid_distance`` and ``configuration``; several
runs each get theirs in a subfolder, and together ``overlay_h1_h2``; a sweep gets
``merit_<name>``, ``ratio_<name>`` (with a baseline) and ``against_<grid key>``.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from matplotlib.figure import Figure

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
    folders: Sequence[Path], out: Path, formats: Sequence[str] = ("png",)
) -> list[Path]:
    """Write the figures of run and sweep ``folders`` under ``out``; returns the files written.

    Raises:
        FolderError: A folder is neither a run nor a sweep (checked for all before plotting).
    """
    kinds = [folder_kind(Path(folder)) for folder in folders]
    alone = len(folders) == 1
    written: list[Path] = []
    runs = []
    for index, (folder, kind) in enumerate(zip(folders, kinds, strict=True)):
        target = out if alone else out / f"{index:02d}-{Path(folder).resolve().name}"
        if kind == "run":
            run = RunData(Path(folder))
            runs.append(run)
            figures = run_figures(run)
        else:
            figures = sweep_figures(SweepData(Path(folder)))
        for stem, fig in figures.items():
            written += style.save(fig, target, stem, formats)
    if len(runs) > 1:
        written += style.save(overlay_figure(runs), out, "overlay_h1_h2", formats)
    return written


__all__ = ["plot_folders", "run_figures"]
