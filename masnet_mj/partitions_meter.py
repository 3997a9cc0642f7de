"""H1 and H2 on both partitions: the cells the robots serve, and the paper's Voronoi cells.

A policy may serve a partition of its own (``Decision.served``: ``power-equitable``'s
equal-workload power cells); the run's ``h1``, ``h2`` are then measured on those cells. The
paper's H1 (eq. 2) and H2 (eq. 5) are on the Voronoi cells (each sensor to its nearest working
robot): the loop keeps them beside, as the tick's ``extra["h1_voronoi"]``, ``["h2_voronoi"]``,
and this meter sums both up for every policy (for a policy that serves the Voronoi cells the
two are the same numbers). Formulas: ``docs/metrics.md``. Plain numpy.
"""

from __future__ import annotations

import math
from array import array
from typing import Any

import numpy as np

from masnet_mj.tick import TickState


class PartitionsMeter:
    """Observes every tick; :meth:`summary` gives the Voronoi cells' H1/H2 figures."""

    def __init__(self) -> None:
        self.h1 = array("d")
        self.h2 = array("d")
        self.served = False  # whether any tick's policy served cells of its own

    def __call__(self, state: TickState) -> None:
        extra = state.extra
        if "h2_voronoi" in extra:
            self.served = True
            self.h1.append(extra["h1_voronoi"])
            self.h2.append(extra["h2_voronoi"])
        else:
            self.h1.append(state.h1)
            self.h2.append(state.h2)

    def summary(self) -> dict[str, Any]:
        """``served_partition`` ("voronoi", or "policy": the policy's own cells, on which the
        run's ``h1_*``, ``h2_*`` are measured); ``h1_voronoi_final``, ``h2_voronoi_final``,
        ``h1_voronoi_tail_mean``, ``h2_voronoi_tail_mean``: the same figures on the Voronoi
        cells, over the summary's tail (the last tenth of the rows, at least one)."""
        out: dict[str, Any] = {"served_partition": "policy" if self.served else "voronoi"}
        for name, column in (("h1", self.h1), ("h2", self.h2)):
            values = np.frombuffer(column, dtype=float)
            if not len(values):  # no tick measured (interrupted at the start)
                out[f"{name}_voronoi_final"] = out[f"{name}_voronoi_tail_mean"] = None
                continue
            tail = max(1, math.ceil(0.1 * len(values)))
            out[f"{name}_voronoi_final"] = float(values[-1])
            out[f"{name}_voronoi_tail_mean"] = float(np.mean(values[-tail:]))
        return out


__all__ = ["PartitionsMeter"]
