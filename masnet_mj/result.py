"""What a run produced, and its ``summary.json`` document. Imports neither MuJoCo nor Rerun."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from masnet_mj.scenario import Scenario


@dataclass
class RunResult:
    """What a run produced: the per-tick series and the final state.

    Attributes:
        scenario: The scenario that ran.
        times: Time of each row [s]. Shape (T,).
        h1: Shape (T,).
        h2: Shape (T,).
        mean_centroid_distance: Shape (T,) [m].
        workloads: Shape (T, n).
        positions_final: Shape (n, 2) [m].
        sources_final: Shape (s, 2) [m].
        wall_time_s: Wall-clock time of the loop [s].
        interrupted: True if a stop signal ended the run early.
        n_sensors: Sensor count.
        warnings: MuJoCo warnings raised during the run, as ``"NAME: count"``.
        status: ``"complete"``, ``"interrupted"`` or ``"diverged"``.
        stop_reason: Why a diverged run stopped, in one line; else None.
        stop_signal: The signal that interrupted the run, or None.
        extra: Further summary figures, merged into ``summary.json``.
        series: Further per-row series, written as extra ``metrics.csv`` columns.
    """

    scenario: Scenario
    times: np.ndarray
    h1: np.ndarray
    h2: np.ndarray
    mean_centroid_distance: np.ndarray
    workloads: np.ndarray
    positions_final: np.ndarray
    sources_final: np.ndarray
    wall_time_s: float
    interrupted: bool
    n_sensors: int
    warnings: list[str] = field(default_factory=list)
    status: str = "complete"
    stop_reason: str | None = None
    stop_signal: int | None = None
    extra: dict[str, Any] = field(default_factory=dict)
    series: dict[str, np.ndarray] = field(default_factory=dict)

    def summary(self) -> dict[str, Any]:
        """The ``summary.json`` document."""
        s = self.scenario
        # The tail is the last tenth of the rows (at least one).
        tail = max(1, int(np.ceil(0.1 * len(self.times))))
        out: dict[str, Any] = {
            "scenario": s.name,
            "scenario_file": s.path,
            "seed": s.seed,
            "algorithm": s.policy.algorithm,
            "safety": s.safety.mode,
            "n_robots": s.robots.count,
            "n_sensors": self.n_sensors,
            "sim_time_s": float(self.times[-1]),
            "wall_time_s": self.wall_time_s,
            "interrupted": self.interrupted,
            "status": self.status,
            "stop_reason": self.stop_reason,
            "h1_final": float(self.h1[-1]),
            "h2_final": float(self.h2[-1]),
            "h1_tail_mean": float(np.mean(self.h1[-tail:])),
            "h2_tail_mean": float(np.mean(self.h2[-tail:])),
            "mean_centroid_distance_final": float(self.mean_centroid_distance[-1]),
            "workloads_final": self.workloads[-1].tolist(),
            "positions_final": self.positions_final.tolist(),
            "sources_final": self.sources_final.tolist(),
            "mujoco_warnings": self.warnings,
        }
        out.update(self.extra)
        return out
