"""The loop over a [network]: a perfect one changes nothing, a lossy one loses what it says,
a late one makes the robots act on stale positions, the metrics stay on the truth, no robot
touches another, and a scenario and a seed give one result."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest

from masnet_mj import metrics
from masnet_mj.partition import partition
from masnet_mj.policies.targets import MODE_ENCROACH
from masnet_mj.scenario import load_scenario
from masnet_mj.simulation import Simulation
from masnet_mj.tick import TickState

sys.path.insert(0, str(Path(__file__).resolve().parent / "data"))
from regenerate_reference import REFERENCE, UNSTABLE_KEYS
from test_reference import _close

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"
DELAY_TICKS = 25  # 0.5 s at 50 Hz


def _run(name: str, *overrides: str, duration: float | None = None, observers=()):
    scenario = load_scenario(SCENARIOS / f"{name}.toml", overrides, duration=duration)
    return Simulation(scenario).run(observers=observers)


def _stable(summary: dict) -> dict:
    return {k: v for k, v in summary.items() if k not in UNSTABLE_KEYS}


@pytest.mark.parametrize(
    ("name", "how"),
    [
        ("paper-static-cvt", "loss=0"),
        ("paper-static-consensus", "loss=0"),
        ("paper-dynamic-consensus", "empty"),
    ],
)
def test_a_perfect_network_gives_the_reference_summaries(tmp_path, name, how):
    if how == "empty":
        path = tmp_path / f"{name}.toml"
        path.write_text((SCENARIOS / f"{name}.toml").read_text() + "\n[network]\n")
        scenario = load_scenario(path, seed=0)
    else:
        scenario = load_scenario(SCENARIOS / f"{name}.toml", ["network.loss=0"], seed=0)
    assert scenario.network.perfect
    actual = _stable(Simulation(scenario).run().summary())
    expected = json.loads((REFERENCE / f"{name}-seed0.json").read_text())
    different = [k for k in expected if not _close(actual[k], expected[k])]
    assert not different, {k: (actual[k], expected[k]) for k in different}
    assert "network" not in actual  # no network modelled: nothing to count


class _Keep:
    """Copies of what each tick measured and decided."""

    def __init__(self) -> None:
        self.states: list[TickState] = []

    def __call__(self, state: TickState) -> None:
        self.states.append(state)

    def column(self, get) -> np.ndarray:
        return np.array([np.array(get(s), copy=True) for s in self.states])


def test_a_lossy_network_loses_its_share_and_the_metrics_stay_true():
    kept = _Keep()
    lossy = _run("paper-static-consensus", "network.loss=0.3", duration=4.0, observers=[kept])
    perfect = _run("paper-static-consensus", duration=4.0)
    net = lossy.summary()["network"]
    assert net["readings_sent"] == 10000 * 201 and net["readings_unreported"] == 0
    assert abs(net["readings_lost"] / net["readings_sent"] - 0.3) <= 0.02
    assert net["readings_lost_fraction"] == net["readings_lost"] / net["readings_sent"]
    assert net["messages_lost"] == 0 and net["messages_sent"] > 0
    # No delay: every reading acted on is of this tick, every message of this tick.
    assert (net["reading_age_mean_s"], net["reading_age_max_s"]) == (0.0, 0.0)
    assert (net["message_age_mean_s"], net["message_age_max_s"]) == (0.0, 0.0)
    # The run differs from the perfect network's, and neither has a contact.
    assert np.max(np.abs(lossy.positions_final - perfect.positions_final)) > 1e-3
    assert lossy.extra["robot_contacts"] == perfect.extra["robot_contacts"] == 0
    # H1 and H2 are the true ones: the brute-force partition of the true readings.
    sim = Simulation(load_scenario(SCENARIOS / "paper-static-consensus.toml"))
    for state in kept.states[::40]:
        truth = partition(sim.sensors, state.readings, state.positions, sim.cell_area)
        np.testing.assert_allclose(state.partition.masses, truth.masses, rtol=1e-9)
        assert state.h2 == pytest.approx(metrics.workload_imbalance(truth.masses), rel=1e-9)
    # The robots believed about 0.7 of their workloads (what got through), reported beside.
    believed = np.array(net["believed_workloads_final"])
    ratio = believed.sum() / np.sum(lossy.summary()["workloads_final"])
    assert 0.65 < ratio < 0.75
    assert kept.states[-1].extra["workload_belief_error"] > 0.2
    # metrics.csv's per-tick losses add up to the summary's.
    assert sum(s.extra["readings_lost"] for s in kept.states) == net["readings_lost"]


def test_with_a_delay_robots_drive_toward_stale_positions():
    kept = _Keep()
    result = _run("paper-static-consensus", "network.delay=0.5", duration=4.0, observers=[kept])
    positions = kept.column(lambda s: s.positions)  # (ticks, n, 2)
    modes = kept.column(lambda s: s.targets.modes)
    leaders = kept.column(lambda s: s.targets.leaders)
    targets = kept.column(lambda s: s.targets.positions)
    assert result.summary()["network"]["delay_ticks"] == DELAY_TICKS
    # Nothing has arrived for the first 25 ticks: the robots hold still (target = position).
    np.testing.assert_array_equal(targets[:DELAY_TICKS], positions[:DELAY_TICKS])
    encroaching = np.argwhere(modes == MODE_ENCROACH)
    assert len(encroaching) > 20
    exact = 0
    for tick, robot in encroaching:
        leader = leaders[tick, robot]
        target = targets[tick, robot]
        # The leader's position as it was heard of: sent at least 25 ticks ago...
        sent = np.flatnonzero(np.all(positions[:, leader] == target, axis=1))
        assert len(sent) and sent.max() <= tick - DELAY_TICKS
        exact += sent.max() == tick - DELAY_TICKS
        # ... and not where the leader is now (it has moved since).
    stale = targets[encroaching[:, 0], encroaching[:, 1]]
    now = positions[encroaching[:, 0], leaders[encroaching[:, 0], encroaching[:, 1]]]
    assert np.median(np.linalg.norm(stale - now, axis=1)) > 1e-4
    # Most links had carried a message every period, so most targets are exactly 25 ticks old.
    assert exact > 0.8 * len(encroaching)
    assert result.extra["robot_contacts"] == 0


def test_with_a_delay_cvt_drives_to_the_centroid_of_the_delay_ago():
    kept = _Keep()
    result = _run("paper-static-cvt", "network.delay=0.5", duration=3.0, observers=[kept])
    targets = kept.column(lambda s: s.targets.positions)
    positions = kept.column(lambda s: s.positions)
    centroids = kept.column(lambda s: s.partition.centroids)  # the true ones
    masses = kept.column(lambda s: s.partition.masses)
    np.testing.assert_array_equal(targets[:DELAY_TICKS], positions[:DELAY_TICKS])
    late, early = slice(DELAY_TICKS, None), slice(None, -DELAY_TICKS)
    held = masses[early] > 0
    np.testing.assert_allclose(targets[late][held], centroids[early][held], rtol=1e-12)
    # Not today's centroid: the robots moved and their cells with them.
    assert np.max(np.abs(targets[late] - centroids[late])) > 1e-2
    assert result.extra["robot_contacts"] == 0


def test_a_scenario_and_a_seed_give_one_result():
    overrides = (
        "network.loss=0.3",
        "network.link_loss=0.2",
        "network.delay=0.1",
        "network.robot_range=0.3",
        "network.sensor_range=0.3",
    )
    first = _stable(_run("paper-static-consensus", *overrides, duration=2.0).summary())
    second = _stable(_run("paper-static-consensus", *overrides, duration=2.0).summary())
    assert first == second
    net = first["network"]
    assert net["messages_lost"] > 0 and net["readings_unreported"] > 0
    # The network's own seed moves the losses, and nothing else's draws.
    other = _run("paper-static-consensus", *overrides, "network.seed=5", duration=2.0).summary()
    assert other["network"]["readings_lost"] != net["readings_lost"]
    assert other["positions_final"] != first["positions_final"]


def test_the_ages_acted_on_are_the_delay_and_cvt_sends_no_messages():
    net = _run("paper-static-cvt", "network.delay=0.1", duration=1.0).summary()["network"]
    # Nothing lost: every robot's cell comes from the readings of exactly 5 ticks ago.
    assert net["delay_ticks"] == 5
    assert net["reading_age_mean_s"] == pytest.approx(0.1) == net["reading_age_max_s"]
    assert net["readings_lost"] == 0 and net["readings_sent"] == 10000 * 51
    # CVT's robots do not talk to one another: no message, no age of one.
    assert net["messages_sent"] == 0 and net["message_age_mean_s"] is None
