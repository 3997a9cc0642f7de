"""H1/H2 on both partitions: the served cells' beside the paper's Voronoi cells', every policy."""

from types import SimpleNamespace
from typing import cast

import pytest

from masnet_mj import metrics
from masnet_mj.partition import partition
from masnet_mj.partitions_meter import PartitionsMeter
from masnet_mj.scenario import load_scenario
from masnet_mj.simulation import Simulation
from masnet_mj.tick import TickState


def _state(h1, h2, extra=None) -> TickState:
    return cast(TickState, SimpleNamespace(h1=h1, h2=h2, extra=extra or {}))


def test_the_tail_is_the_last_tenth_of_the_rows_on_the_voronoi_cells():
    meter = PartitionsMeter()
    for k in range(20):  # served H2 k, Voronoi H2 100 + k: the tail is rows 18 and 19
        meter(_state(1.0, float(k), {"h1_voronoi": 2.0, "h2_voronoi": 100.0 + k}))
    summary = meter.summary()
    assert summary["served_partition"] == "policy"
    assert summary["h2_voronoi_tail_mean"] == 118.5 and summary["h2_voronoi_final"] == 119.0
    assert summary["h1_voronoi_tail_mean"] == 2.0


def test_a_policy_on_the_voronoi_cells_reports_the_same_figures_twice():
    scenario = load_scenario("scenarios/paper-static-cvt.toml", duration=2.0)
    summary = Simulation(scenario).run().summary()
    assert summary["served_partition"] == "voronoi"
    for name in ("h1", "h2"):
        assert summary[f"{name}_voronoi_tail_mean"] == summary[f"{name}_tail_mean"]
        assert summary[f"{name}_voronoi_final"] == summary[f"{name}_final"]


def test_power_equitable_reports_the_papers_h2_on_the_voronoi_cells_beside_its_own():
    scenario = load_scenario(
        "scenarios/paper-static-consensus.toml",
        ["policy.algorithm=power-equitable", "safety.mode=none"],
        duration=3.0,
    )
    sim = Simulation(scenario)
    states: list[TickState] = []
    summary = sim.run(observers=[states.append]).summary()
    last = states[-1]
    cells = partition(sim.sensors, last.readings, last.positions, sim.cell_area)
    h1 = metrics.information_uncertainty(
        sim.sensors, last.readings, last.positions, cells.assignment, sim.cell_area
    )
    assert summary["served_partition"] == "policy"
    assert summary["h2_voronoi_final"] == pytest.approx(
        metrics.workload_imbalance(cells.masses), rel=1e-12
    )
    assert summary["h1_voronoi_final"] == pytest.approx(h1, rel=1e-12)
    # The power cells balance far better than the nearest-robot cells of the same positions.
    assert summary["h2_final"] < 1e-2 * summary["h2_voronoi_final"]
