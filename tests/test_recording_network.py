"""Over a [network] the recording shows what the robots believe (their believed centroids
beside the true ones, the error between) and the losses as events; without one, nothing new."""

from __future__ import annotations

import numpy as np
from rrd_helpers import Recording

from masnet_mj import recording
from masnet_mj.scenario import load_scenario
from masnet_mj.simulation import Simulation
from masnet_mj.tick import TickState


def _record(tmp_path, scenario_dir, *overrides: str):
    sim = Simulation(
        load_scenario(scenario_dir / "paper-static-consensus.toml", overrides, duration=0.5)
    )
    rrd = tmp_path / "run.rrd"
    recorder = recording.Recorder(sim.info, recording.open_stream(rrd=rrd), hz=20)
    states: list[TickState] = []
    sim.run(observers=[recorder, states.append])
    assert recorder.close() is None
    return Recording(rrd), states


def test_the_believed_centroids_and_the_losses_are_recorded(tmp_path, scenario_dir):
    rec, states = _record(tmp_path, scenario_dir, "network.loss=0.3", "network.link_loss=0.3")
    ticks, _, points = rec.rows("/arena/believed_centroids", "Points2D:positions")
    assert len(ticks) == 11  # 0.5 s at 20 Hz, and the last tick
    last = np.array([[p[0], p[1]] for p in points[-1]], dtype=float)
    final = states[-1]
    assert final.believed is not None
    np.testing.assert_allclose(last, final.believed.centroids, rtol=1e-6)
    # What a robot believes is not the truth: loss moved its centroids.
    assert np.max(np.abs(final.believed.centroids - final.partition.centroids)) > 1e-4
    assert "/arena/belief_errors" in rec.entities
    ticks, _, texts = rec.rows("/events", "TextLog:text")
    assert len(ticks) >= 10 and "robot messages and" in str(texts[1])
    messages = sum(int(str(t).split(": ")[1].split()[0]) for t in texts)
    assert messages == sum(s.extra["messages_lost"] for s in states)


def test_a_perfect_network_records_no_beliefs(tmp_path, scenario_dir):
    rec, states = _record(tmp_path, scenario_dir)
    assert all(s.believed is None for s in states)
    assert not {"/arena/believed_centroids", "/arena/belief_errors", "/events"} & rec.entities
