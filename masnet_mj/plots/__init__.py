"""Figures of runs and sweeps with matplotlib, headless (Agg): ``masnet-mj plot``.

The paper's figures from a run folder (H1 and H2, workloads, distance to the centroids, the
final configuration), several runs overlaid, and a sweep's per-seed distributions.
"""

from masnet_mj.plots.configuration import configuration_figure
from masnet_mj.plots.figures import plot_folders, run_figures
from masnet_mj.plots.folders import RunData, SweepData, folder_kind
from masnet_mj.plots.run_figures import (
    centroid_distance_figure,
    objectives_figure,
    overlay_figure,
    workloads_figure,
)
from masnet_mj.plots.sweep_figures import box_figure, sweep_figures

__all__ = [
    "RunData",
    "SweepData",
    "box_figure",
    "centroid_distance_figure",
    "configuration_figure",
    "folder_kind",
    "objectives_figure",
    "overlay_figure",
    "plot_folders",
    "run_figures",
    "sweep_figures",
    "workloads_figure",
]
