"""The policy registry: names to classes, and the errors for unknown or taken names."""

from pathlib import Path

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

SCENARIO = Path(__file__).resolve().parent.parent / "scenarios" / "paper-static-cvt.toml"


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


#: A value other than the default for every policy key but the algorithm, in two valid sets
#: (``encroach = "expected"`` takes no decision period).
OTHER_POLICY_VALUES = (
    [
        "policy.encroach_gain=0.5",
        "policy.graph='complete'",
        "policy.ba_edges=1",
        "policy.graph_seed=7",
        "policy.settle_tolerance=0.2",
        "policy.decision_period=0.1",
        "policy.target_smoothing=0.1",
        "policy.hold_distance=0.01",
    ],
    ["policy.encroach='expected'", "policy.ba_edges=3", "policy.graph_seed=3"],
)


def test_every_policy_key_has_another_value_in_the_test():
    from masnet_mj.scenario.values import public_fields

    named = {item.split("=")[0] for items in OTHER_POLICY_VALUES for item in items}
    keys = {f"policy.{f.name}" for f in public_fields(PolicyConfig)}
    assert named == keys - {"policy.algorithm"}


@pytest.mark.parametrize("name", [n for n in policy_names() if policy_class(n).reads is not None])
def test_a_policy_is_unchanged_by_the_keys_it_says_it_does_not_read(name):
    """``Policy.reads`` is what a sweep's baseline trusts: the run of a policy must be the same,
    bit for bit, whatever the values of the policy keys it does not read."""
    from masnet_mj.simulation import Simulation

    reads = policy_class(name).reads
    base = ["robots.count=5", f"policy.algorithm='{name}'"]

    def run(extra):
        scenario = load_scenario(SCENARIO, base + extra, duration=0.4)
        return Simulation(scenario).run()

    reference = run([])
    for items in OTHER_POLICY_VALUES:
        unread = [item for item in items if item.split("=")[0].split(".")[1] not in reads]
        other = run(unread)
        for series in ("h1", "h2", "times", "workloads", "mean_centroid_distance"):
            np.testing.assert_array_equal(getattr(other, series), getattr(reference, series))
        np.testing.assert_array_equal(other.positions_final, reference.positions_final)
        for key, column in reference.series.items():
            np.testing.assert_array_equal(other.series[key], column)


def test_a_plug_in_policy_that_does_not_say_reads_every_key():
    from masnet_mj.scenario.algorithms import algorithm_traits

    class Quiet(Policy):
        def decide(self, observation: Observation, rng: np.random.Generator) -> Decision:
            return Decision(cvt_targets(observation.partition.centroids))

    register_policy("quiet-test", Quiet)
    assert algorithm_traits("quiet-test").reads is None
    assert algorithm_traits("cvt").reads == frozenset()
