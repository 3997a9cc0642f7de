"""The model files are the one home of the physics: scenario defaults and hull size follow them."""

import mujoco
import pytest

from masnet_mj.model_files import models_dir, physics
from masnet_mj.scenario import ROBOT_RADIUS, ControlConfig


def test_physics_constants_are_those_mujoco_compiles():
    arena = mujoco.MjModel.from_xml_path(str(models_dir() / "arena.xml"))
    robot = mujoco.MjModel.from_xml_path(str(models_dir() / "robot.xml"))
    constants = physics()
    assert constants.timestep == arena.opt.timestep
    assert constants.force_limit == pytest.approx(robot.actuator_ctrlrange[0, 1])
    assert constants.hull_radius == robot.geom("hull").size[0]


def test_scenario_defaults_follow_the_model_files():
    constants = physics()
    assert ControlConfig().timestep == constants.timestep
    assert ControlConfig().force_limit == constants.force_limit
    assert ROBOT_RADIUS == constants.hull_radius
