"""The recording shows failed robots (grey) and fault events (a line in ``events``)."""

from __future__ import annotations

import numpy as np
from rrd_helpers import Recording

from masnet_mj import recording
from masnet_mj.recording.styles import MODE_COLORS, MODE_FAILED
from masnet_mj.scenario import load_scenario
from masnet_mj.simulation import Simulation


def test_a_failed_robot_is_grey_and_its_failure_an_event(tmp_path, scenario_dir):
    path = tmp_path / "faults.toml"
    path.write_text(
        (scenario_dir / "paper-static-consensus.toml").read_text()
        + '\n[[faults]]\nkind = "robot_fails"\ntime = 0.5\nrobot = 3\n'
    )
    sim = Simulation(load_scenario(path, duration=1.0))
    rrd = tmp_path / "run.rrd"
    recorder = recording.Recorder(sim.info, recording.open_stream(rrd=rrd), hz=20)
    sim.run(observers=[recorder])
    assert recorder.close() is None
    rec = Recording(rrd)
    ticks, _, texts = rec.rows("/events", "TextLog:text")
    assert list(ticks) == [25] and "robot_03 failed" in str(texts[0])
    ticks, _, colors = rec.rows("/arena/robots", "Points2D:colors")
    last = np.array([int(c) for c in colors[-1]], dtype=np.uint32)
    grey = int.from_bytes(bytes([*MODE_COLORS[MODE_FAILED], 255]), "big")
    assert last[3] == grey and ticks[-1] >= 25
