"""No silent divergence: an unstable or overflowing run stops with status diverged, exit 3."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from masnet_mj.cli import main

SCENARIO = Path(__file__).resolve().parent.parent / "scenarios" / "paper-static-cvt.toml"


def _reject(constant: str) -> None:
    raise ValueError(constant)


@pytest.mark.parametrize(
    ("overrides", "cause"),
    [
        (["control.kp=1e6", "control.force_limit=1e6", "safety.mode=none"], "left the arena"),
        (["control.rate=1", "control.timestep=1"], "left the arena"),
        (["field.amplitude=1e308"], "the field overflows"),
        (["sensors.noise_std=1e308"], "the field overflows"),
        (["sources.motion=drift", "sources.drift_time=1e-308"], "source positions are not finite"),
    ],
)
def test_divergence_stops_the_run_with_its_cause(tmp_path, monkeypatch, capsys, overrides, cause):
    monkeypatch.chdir(tmp_path)
    args = ["run", str(SCENARIO), "--out", "o", "--duration", "3"]
    for item in overrides:
        args += ["--set", item]
    assert main(args) == 3
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("masnet-mj: diverged: ") and cause in err
    summary = json.loads((tmp_path / "o" / "summary.json").read_text(), parse_constant=_reject)
    assert summary["status"] == "diverged" and cause in summary["stop_reason"]
    assert summary["sim_time_s"] < 3
    # MuJoCo's complaints stay in the summary, never in the working directory
    assert sorted(p.name for p in tmp_path.iterdir()) == ["o"]


def test_a_sound_run_is_complete():
    from masnet_mj.scenario import load_scenario
    from masnet_mj.simulation import Simulation

    result = Simulation(load_scenario(SCENARIO, duration=1.0)).run()
    assert result.status == "complete" and result.stop_reason is None


def test_quick_check_defers_to_the_full_one_on_overflow_and_nan():
    from dataclasses import replace

    from masnet_mj.health import divergence
    from masnet_mj.scenario import load_scenario
    from masnet_mj.simulation import Simulation

    states = []
    Simulation(load_scenario(SCENARIO, duration=0.04)).run(observers=[states.append])
    state = states[-1]
    assert divergence(state, 1.0, 0.02) is None
    # Finite but huge velocities overflow the quick check's sum: still sound.
    huge = replace(state, velocities=np.full_like(state.velocities, 1e308))
    with np.errstate(over="ignore"):  # as in the loop
        assert divergence(huge, 1.0, 0.02) is None
    nan = replace(state, velocities=np.full_like(state.velocities, np.nan))
    assert divergence(nan, 1.0, 0.02) == (
        "robot state is not finite at t = 0.04 s: the physics is unstable; lower control.kp, "
        "control.force_limit or control.timestep"
    )
    outside = state.positions.copy()
    outside[3] = [1.5, 0.5]
    assert divergence(replace(state, positions=outside), 1.0, 0.02).startswith(
        "robot 3 left the arena at t = 0.04 s at (1.5, 0.5)"
    )
