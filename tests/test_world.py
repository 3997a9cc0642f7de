"""The MjSpec-built scene: names, start state, physics from the model files, contacts."""

import mujoco
import numpy as np

from masnet_mj.camera import top_down_view as camera_view
from masnet_mj.naming import robot_prefix, source_prefix
from masnet_mj.scenario import load_scenario
from masnet_mj.simulation import Simulation
from masnet_mj.world import World, build_spec, models_dir


def test_every_shipped_scenario_compiles_and_steps_without_warning(scenario_dir):
    for path in sorted(scenario_dir.glob("paper-*.toml")):
        result = Simulation(load_scenario(path, duration=1.0)).run()
        assert result.warnings == [], path.name
        assert len(result.times) == 51


def test_scene_names_and_start_state():
    start = np.array([[0.1, 0.1], [0.5, 0.2], [0.8, 0.9]])
    world = World.build(start, np.array([[0.3, 0.3]]))
    m = world.model
    for i in range(3):
        for name in ("slide_x", "slide_y"):
            assert mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, f"{robot_prefix(i)}{name}") >= 0
        assert mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, f"{robot_prefix(i)}center") >= 0
    marker = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, f"{source_prefix(0)}marker")
    assert m.body_mocapid[marker] == world.mocap_ids[0] == 0
    assert m.nkey == 0  # the robot's home key is not copied once per robot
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


def test_physics_comes_from_the_model_files_unless_given():
    arena = mujoco.MjSpec.from_file(str(models_dir() / "arena.xml"))
    robot = mujoco.MjSpec.from_file(str(models_dir() / "robot.xml"))
    world = World.build(np.array([[0.5, 0.5]]), np.zeros((0, 2)))
    assert world.model.opt.timestep == arena.option.timestep
    np.testing.assert_array_equal(world.model.actuator_ctrlrange[0], robot.actuators[0].ctrlrange)
    assert world.force_limit == robot.actuators[0].ctrlrange[1]
    world = World.build(np.array([[0.5, 0.5]]), np.zeros((0, 2)), timestep=0.001, force_limit=0.1)
    assert world.model.opt.timestep == 0.001
    np.testing.assert_array_equal(world.model.actuator_ctrlrange, [[-0.1, 0.1]] * 2)
    assert world.force_limit == 0.1


def test_source_markers_leave_the_robots_motion_unchanged():
    start = np.array([[0.45, 0.5], [0.55, 0.5]])
    force = np.array([[0.2, 0.0], [-0.2, 0.0]])
    alone = World.build(start, np.zeros((0, 2)))
    # Markers right where the robots collide.
    marked = World.build(start, np.array([[0.5, 0.5], [0.48, 0.5]]))
    for world in (alone, marked):
        world.step(force, 200)
    np.testing.assert_array_equal(marked.positions(), alone.positions())
    np.testing.assert_array_equal(marked.velocities(), alone.velocities())
    assert marked.contact_count == alone.contact_count > 0


def test_arena_size_scales_walls_joint_ranges_and_camera():
    world = World.build(np.array([[2.5, 2.5]]), np.zeros((0, 2)), arena_size=3.0)
    m = world.model
    np.testing.assert_allclose(m.jnt_range[:2], [[0.02, 2.98], [0.02, 2.98]])
    plane = {name: m.geom(f"wall_{name}_collision").pos[:2] for name in ("west", "east", "north")}
    np.testing.assert_allclose(plane["west"], [0.0, 1.5])
    np.testing.assert_allclose(plane["east"], [3.0, 1.5])
    np.testing.assert_allclose(plane["north"], [1.5, 3.0])
    np.testing.assert_allclose(m.geom("wall_east").pos[:2], [3.01, 1.5])
    np.testing.assert_allclose(m.geom("wall_east").size[1], 1.52)
    np.testing.assert_allclose(m.geom("floor").size[:2], [1.5, 1.5])
    x, y, height, fovy = camera_view(m)
    # The camera sees the whole arena: half its view at floor level spans half the side.
    assert (x, y) == (1.5, 1.5)
    assert height * np.tan(np.radians(fovy / 2)) >= 1.5
    # A robot pushed east stops at the scaled wall.
    world.step(np.array([[0.2, 0.0]]), 500)
    assert 2.9 < world.positions()[0, 0] <= 2.98 + 1e-3


def test_unit_arena_is_the_model_files():
    default = World.build(np.array([[0.5, 0.5]]), np.zeros((0, 2)))
    unit = World.build(np.array([[0.5, 0.5]]), np.zeros((0, 2)), arena_size=1.0)
    for attr in ("geom_pos", "geom_size", "jnt_range", "cam_pos", "light_pos"):
        np.testing.assert_array_equal(getattr(default.model, attr), getattr(unit.model, attr))
    np.testing.assert_allclose(default.model.cam_pos[0], [0.5, 0.5, 1.45])


def _attached_spec(n_robots: int, n_sources: int) -> mujoco.MjSpec:
    """The scene as MjSpec.attach builds it: the reference for the copied scene."""
    spec = mujoco.MjSpec.from_file(str(models_dir() / "arena.xml"))
    robot = mujoco.MjSpec.from_file(str(models_dir() / "robot.xml"))
    for key in list(robot.keys):
        robot.delete(key)
    source = mujoco.MjSpec.from_file(str(models_dir() / "source.xml"))
    spec.copy_during_attach = True
    for i in range(n_robots):
        spec.attach(robot, prefix=robot_prefix(i), frame=spec.worldbody.add_frame())
    for j in range(n_sources):
        spec.attach(source, prefix=source_prefix(j), frame=spec.worldbody.add_frame())
    return spec


def test_copied_scene_compiles_to_the_attached_one():
    copied = build_spec(30, 3).compile()
    attached = _attached_spec(30, 3).compile()
    assert copied.names == attached.names
    compared = 0
    for attr in dir(attached):
        value = getattr(attached, attr, None)
        if attr.startswith("_") or not isinstance(value, np.ndarray | int | float):
            continue
        np.testing.assert_array_equal(getattr(copied, attr), value, err_msg=attr)
        compared += 1
    assert compared > 100


def _push_together(world: World, step) -> list[int]:
    """Contact counts per tick while three robots are pushed into each other, then apart."""
    counts = []
    for tick in range(60):
        inward = tick < 30
        force = np.array([[0.2, 0.0], [0.0, 0.0], [-0.2, 0.0]]) * (1 if inward else -1)
        step(world, force)
        counts.append(world.contact_count)
    return counts


def test_one_call_of_nstep_counts_the_contacts_of_every_step():
    start = np.array([[0.3, 0.5], [0.5, 0.5], [0.7, 0.5]])

    def single_steps(world: World, force: np.ndarray) -> None:
        world.data.ctrl[world.actuator_ids] = force
        for _ in range(5):
            mujoco.mj_step(world.model, world.data)
            world.contact_count += world.robot_contacts()

    looped, batched = World.build(start, np.zeros((0, 2))), World.build(start, np.zeros((0, 2)))
    expected = _push_together(looped, single_steps)
    assert _push_together(batched, lambda w, f: w.step(f, 5)) == expected
    assert expected[-1] > 0
    np.testing.assert_array_equal(batched.data.qpos, looped.data.qpos)
    np.testing.assert_array_equal(batched.data.qvel, looped.data.qvel)
    assert mujoco.get_mjcb_control() is None  # the counting callback is removed again
