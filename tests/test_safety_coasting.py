"""A robot whose motors are off coasts: the others keep clear of where it will be, and nobody
steers it (ReferenceFilter.drive)."""

from pathlib import Path

import numpy as np
import pytest
from test_safety_groups import layers

from masnet_mj.scenario import load_scenario
from masnet_mj.simulation import Simulation

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"

# Robot 0 heads right at robot 1, whose hull is 6 mm away (min_distance is 5 mm); robot 1
# coasts left, towards it, at 5 cm/s; robot 2 is far from both.
POSITIONS = np.array([[0.3, 0.5], [0.346, 0.5], [0.3, 0.2]])
TARGETS = np.array([[0.7, 0.5], [0.346, 0.5], [0.3, 0.2]])
VELOCITIES = np.array([[0.0, 0.0], [-0.05, 0.0], [0.0, 0.0]])
DRIVEN = np.array([True, False, True])


@pytest.mark.parametrize("grouped", [True, False])
def test_a_coasting_robot_keeps_its_motion_and_the_other_backs_off(grouped: bool) -> None:
    layer = layers(POSITIONS)[0 if grouped else 1]
    steered = layer.filter(POSITIONS, VELOCITIES, TARGETS, np.ones(3))
    layer.drive(DRIVEN)
    reference = layer.filter(POSITIONS, VELOCITIES, TARGETS, np.ones(3))
    assert not reference.failed
    v = reference.velocities
    np.testing.assert_allclose(v[1], VELOCITIES[1], rtol=0.0, atol=1e-12)  # not steered
    # The row of the pair, with robot 1's step given: v0 - v1 <= rate (gap - min_distance).
    gap = 0.046 - 0.04
    bound = layer.approach_rate * (gap - layer.tuning.min_distance) + VELOCITIES[1, 0]
    assert bound < 0.0  # robot 0 must back away from the robot coming at it
    np.testing.assert_allclose(v[0], [bound, 0.0], rtol=0.0, atol=1e-9)
    np.testing.assert_allclose(v[2], 0.0, atol=1e-12)
    # Driven, robot 1 was planned to make way (it cannot: its motors are off).
    assert steered.velocities[1, 0] > 0.0 and steered.velocities[0, 0] > 0.0
    layer.reset()  # every robot driven again
    again = layer.filter(POSITIONS, VELOCITIES, TARGETS, np.ones(3))
    np.testing.assert_array_equal(again.velocities, steered.velocities)


def test_two_coasting_robots_have_no_row_and_driving_all_steers_again() -> None:
    layer = layers(POSITIONS)[0]
    towards = np.array([[0.05, 0.0], [-0.05, 0.0], [0.0, 0.0]])  # 0 and 1 closing fast
    layer.drive(np.array([False, False, True]))
    reference = layer.filter(POSITIONS, towards, TARGETS, np.ones(3))
    assert not reference.failed  # nobody can keep them apart: no infeasible row
    np.testing.assert_allclose(reference.velocities[:2], towards[:2], rtol=0.0, atol=1e-12)
    layer.drive(np.ones(3, dtype=bool))
    driven = layer.filter(POSITIONS, towards, TARGETS, np.ones(3)).velocities
    assert driven[0, 0] - driven[1, 0] < 0.05  # the row is back


@pytest.mark.parametrize(
    ("scenario", "faults", "coupling"),
    [
        ("paper-static-consensus", '[{kind="robot_fails", time=2.0, robot=0}]', "joint"),
        ("paper-static-cvt", '[{kind="robot_joins", time=4.0, robot=3}]', "joint"),
        (
            "swarm-100",
            '[{kind="robot_fails", time=0.5, robot=5}, {kind="robot_fails", time=0.5, robot=50}]',
            "joint",
        ),
        ("paper-static-consensus", '[{kind="robot_fails", time=2.0, robot=0}]', "split"),
        (
            "swarm-100",
            '[{kind="robot_fails", time=0.5, robot=5}, {kind="robot_joins", time=1.0, robot=50}]',
            "split",
        ),
    ],
)
def test_no_robot_runs_into_one_whose_motors_are_off(
    scenario: str, faults: str, coupling: str
) -> None:
    # Before the coasting robots were given their own motion, the layer planned them to make
    # way: 602 contacts in the first case over these 6 s, 426 in the swarm's 4 s.
    duration = 4.0 if scenario.startswith("swarm") else 6.0
    path = SCENARIOS / f"{scenario}.toml"
    overrides = [f"faults={faults}", f'safety.coupling="{coupling}"']
    result = Simulation(load_scenario(path, overrides, duration=duration)).run()
    summary = result.summary()
    assert summary["robot_contacts"] == 0
    assert summary["min_pair_distance"] > 0.04  # the hulls (radius 0.02 m) never touch
