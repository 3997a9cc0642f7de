"""The MJCF models and the MjSpec-built scene: compile, step, warn about nothing."""

import mujoco
import numpy as np
import pytest

from masnet_mj.scenario import load_scenario
from masnet_mj.simulation import Simulation
from masnet_mj.world import World, models_dir


@pytest.mark.parametrize("name", ["robot.xml", "arena.xml"])
def test_model_files_compile_alone(name):
    model = mujoco.MjModel.from_xml_path(str(models_dir() / name))
    data = mujoco.MjData(model)
    mujoco.mj_step(model, data)
    assert not any(data.warning[i].number for i in range(int(mujoco.mjtWarning.mjNWARNING)))


def test_every_shipped_scenario_compiles_and_steps_without_warning(scenario_dir):
    for path in sorted(scenario_dir.glob("*.toml")):
        result = Simulation(load_scenario(path, duration=1.0)).run()
        assert result.warnings == [], path.name
        assert len(result.times) == 51


def test_scene_names_and_start_state():
    start = np.array([[0.1, 0.1], [0.5, 0.2], [0.8, 0.9]])
    world = World.build(start, np.array([[0.3, 0.3]]))
    m = world.model
    for i in range(3):
        for name in ("slide_x", "slide_y"):
            assert mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, f"robot_{i:02d}/{name}") >= 0
        assert mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, f"robot_{i:02d}/center") >= 0
    np.testing.assert_array_equal(world.positions(), start)
    np.testing.assert_array_equal(world.velocities(), 0.0)
    np.testing.assert_allclose(world.data.site_xpos[:3, :2], start)  # qpos is world position
    np.testing.assert_allclose(world.data.mocap_pos[0, :2], [0.3, 0.3])
    np.testing.assert_allclose(m.actuator_ctrlrange, [[-0.2, 0.2]] * 6)


def test_force_accelerates_robot_by_f_over_m():
    world = World.build(np.array([[0.5, 0.5]]), np.zeros((0, 2)), timestep=0.002)
    world.step(np.array([[0.1, 0.0]]), 50)  # 0.1 s at 0.1 N on 0.1 kg: a = 1 m/s^2
    v = world.velocities()[0]
    np.testing.assert_allclose(v[0], 0.1, rtol=0.02)  # joint damping takes a little
    assert abs(v[1]) < 1e-12


def test_walls_and_joint_ranges_hold_robots_inside():
    world = World.build(np.array([[0.05, 0.05]]), np.zeros((0, 2)))
    world.step(np.array([[-0.2, -0.2]]), 500)
    p = world.positions()[0]
    assert np.all(p > 0.02 - 2e-3)


def test_robot_contacts_are_counted():
    world = World.build(np.array([[0.45, 0.5], [0.55, 0.5]]), np.zeros((0, 2)))
    world.step(np.array([[0.2, 0.0], [-0.2, 0.0]]), 200)
    assert world.contact_count > 0
    assert world.robot_contacts() == 1
