"""Shared fixtures: the paper scenarios run once per test session."""

from __future__ import annotations

from pathlib import Path

import pytest

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"


@pytest.fixture(scope="session")
def scenario_dir() -> Path:
    return SCENARIOS


@pytest.fixture(scope="session")
def paper_runs():
    """Full runs of paper-static-cvt and paper-static-consensus with the same seed."""
    from masnet_mj.scenario import load_scenario
    from masnet_mj.simulation import Simulation

    runs = {}
    for name in ("paper-static-cvt", "paper-static-consensus"):
        sim = Simulation(load_scenario(SCENARIOS / f"{name}.toml", seed=0))
        runs[name] = (sim, sim.run())
    return runs


@pytest.fixture(autouse=True)
def _restore_policy_registry():
    """Policies that a test registers (the README example, test policies) end with the test."""
    from masnet_mj.policies import registry

    saved = dict(registry._POLICIES)
    yield
    registry._POLICIES.clear()
    registry._POLICIES.update(saved)
