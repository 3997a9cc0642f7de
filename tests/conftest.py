"""Shared fixtures: the paper scenarios run once per test session; the third-party marker."""

from __future__ import annotations

import fnmatch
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
    """Policies that a test registers (the README example, test policies) end with the test,
    in the policy registry and in the scenario's table of names that it fills in."""
    from masnet_mj.policies import registry
    from masnet_mj.scenario import algorithms

    saved = dict(registry._POLICIES)
    saved_traits = dict(algorithms._ALGORITHMS)
    yield
    registry._POLICIES.clear()
    registry._POLICIES.update(saved)
    algorithms._ALGORITHMS.clear()
    algorithms._ALGORITHMS.update(saved_traits)


#: The test modules that exercise third-party APIs (Rerun, the viewer, videos, Ray, mink and
#: the QP solvers, MuJoCo's world and physics, matplotlib): marked ``third_party``, so that CI
#: runs them again against the lowest and the newest releases the ranges allow
#: (``pytest -m third_party``).
THIRD_PARTY_MODULES = (
    "test_recording_*",
    "test_video",
    "test_experiments_backends",
    "test_safety*",
    "test_group_qp",
    "test_sparse_qp",
    "test_world",
    "test_models",
    "test_model_files",
    "test_simulation",
    "test_reference",
    "test_plots",
    "test_versions",
    "test_envs",
)


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    for item in items:
        module = Path(str(item.fspath)).stem
        if any(fnmatch.fnmatch(module, pattern) for pattern in THIRD_PARTY_MODULES):
            item.add_marker(pytest.mark.third_party)
