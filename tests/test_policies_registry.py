"""The policy registry: names to classes, and the errors for unknown or taken names."""

import numpy as np
import pytest

from masnet_mj.exceptions import PolicyError, ScenarioError
from masnet_mj.policies import (
    ConsensusPolicy,
    CvtPolicy,
    Decision,
    Observation,
    Policy,
    cvt_targets,
    make_policy,
    policy_class,
    policy_names,
    register_policy,
)
from masnet_mj.scenario import GasConfig, PolicyConfig, Scenario, load_scenario


def test_shipped_policies_are_registered_in_order():
    assert policy_names()[:3] == ("cvt", "consensus", "cvt-exact")
    assert policy_class("consensus") is ConsensusPolicy


def test_unknown_policy_lists_the_available_names():
    with pytest.raises(PolicyError) as err:
        policy_class("lloyd")
    assert str(err.value).startswith(
        "unknown value 'lloyd'. Available: cvt, consensus, cvt-exact, power-equitable"
    )


def test_a_name_cannot_be_taken_twice():
    with pytest.raises(PolicyError, match="policy 'cvt' is already registered"):
        register_policy("cvt", ConsensusPolicy)
    register_policy("cvt", CvtPolicy)  # the same class again is harmless


def test_unknown_policy_in_a_scenario_file_is_one_line(scenario_dir):
    with pytest.raises(ScenarioError) as err:
        load_scenario(scenario_dir / "paper-static-cvt.toml", ["policy.algorithm=lloyd"])
    assert str(err.value).startswith(
        "--set: policy.algorithm: unknown value 'lloyd'. Available: cvt, consensus, cvt-exact, power-equitable"
    )


class _Still(Policy):
    """Every robot targets where it stands."""

    def decide(self, observation: Observation, rng: np.random.Generator) -> Decision:
        return Decision(cvt_targets(observation.positions))


def test_a_registered_policy_is_made_from_the_scenario(scenario_dir):
    register_policy("test-still", _Still)
    scenario = load_scenario(
        scenario_dir / "paper-static-cvt.toml", ["policy.algorithm=test-still"]
    )
    policy = make_policy(scenario)
    assert isinstance(policy, _Still) and len(policy.eternal_links) == 0


class _Graphed(_Still):
    """Uses the eternal graph: the scenario checks the graph keys for it."""

    uses_graph = True


class _Plumed(_Still):
    """Integrates the analytic plumes: the scenario asks for the analytic gas."""

    needs_plumes = True


def test_a_registered_policy_brings_its_traits_to_the_scenario_checks():
    # The scenario imports no policy: registering the class is what its checks read.
    register_policy("test-graphed", _Graphed)
    with pytest.raises(ScenarioError) as err:
        PolicyConfig(algorithm="test-graphed", ba_edges=4)
    assert str(err.value) == (
        "PolicyConfig: policy.ba_edges: must be at most 3 (the seed graph has 3 nodes)"
    )
    register_policy("test-plumed", _Plumed)
    with pytest.raises(ScenarioError) as err:
        Scenario(
            policy=PolicyConfig(algorithm="test-plumed"), gas=GasConfig(model="neutralization")
        )
    assert str(err.value) == (
        "Scenario: policy.algorithm: 'test-plumed' integrates the analytic plumes, so it needs "
        "gas.model = 'analytic'"
    )
