"""Experiments: seed sweeps and parameter grids, run locally or on Ray, summarised in tables.

Modules: :mod:`.spec` (seeds, grid, tasks and their folder names), :mod:`.runner` (one task
into its folder), :mod:`.backends` (local worker processes, Ray), :mod:`.stats` (median,
quartiles, bootstrap interval), :mod:`.tables` (the CSV tables), :mod:`.sweep` (the whole).
"""

from masnet_mj.experiments.spec import SweepSpec, Task, parse_grid, parse_seeds
from masnet_mj.experiments.sweep import SweepOutcome, build_spec, run_sweep

__all__ = [
    "SweepOutcome",
    "SweepSpec",
    "Task",
    "build_spec",
    "parse_grid",
    "parse_seeds",
    "run_sweep",
]
