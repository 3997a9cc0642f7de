"""Every MJCF file in models/ and every scenario's World compile and step without a warning.

As MuJoCo Menagerie tests its models: each one is stepped for 1 s of simulated time under
random controls spanning the full control range, from its ``home`` keyframe when it has one, and
any MuJoCo warning (``data.warning``) fails the test.
"""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pytest

from masnet_mj.scenario import load_scenario
from masnet_mj.simulation import Simulation
from masnet_mj.world import models_dir

MODEL_FILES = sorted(models_dir().glob("*.xml"))
# The paper's scenarios; the swarm ones are benchmarks (benchmarks/run.py), too big to run here.
SCENARIOS = sorted((Path(__file__).resolve().parent.parent / "scenarios").glob("*.toml"))
SEED = 0


def warnings(data: mujoco.MjData) -> list[str]:
    """The warnings MuJoCo raised, as ``"NAME: count"``."""
    counts = [
        (kind, int(data.warning[kind].number)) for kind in range(int(mujoco.mjtWarning.mjNWARNING))
    ]
    return [f"{mujoco.mjtWarning(kind).name}: {n}" for kind, n in counts if n]


def step_randomly(model: mujoco.MjModel, data: mujoco.MjData, duration: float = 1.0) -> None:
    """Step for `duration` [s], every ctrl drawn afresh each step, uniform in its ctrlrange."""
    rng = np.random.default_rng(SEED)
    lo, hi = model.actuator_ctrlrange.T
    for _ in range(round(duration / model.opt.timestep)):
        data.ctrl[:] = rng.uniform(lo, hi)
        mujoco.mj_step(model, data)


def test_models_folder_holds_the_files_the_readme_describes():
    names = [path.name for path in MODEL_FILES]
    assert names == ["arena.xml", "robot.xml", "scene.xml", "source.xml"]


@pytest.mark.parametrize("path", MODEL_FILES, ids=lambda path: path.name)
def test_model_file_steps_one_second_without_warning(path):
    model = mujoco.MjModel.from_xml_path(str(path))
    data = mujoco.MjData(model)
    home = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_KEY, "home")
    if home >= 0:
        mujoco.mj_resetDataKeyframe(model, data, home)
    step_randomly(model, data)
    assert data.time == pytest.approx(1.0)
    assert warnings(data) == []


@pytest.mark.parametrize("path", SCENARIOS, ids=lambda path: path.stem)
def test_scenario_world_steps_one_second_without_warning(path):
    world = Simulation(load_scenario(path, seed=SEED)).world
    step_randomly(world.model, world.data)
    assert world.data.time == pytest.approx(1.0)
    assert warnings(world.data) == []


def test_home_keys_are_inside_the_joint_ranges():
    for path in ("robot.xml", "scene.xml"):
        model = mujoco.MjModel.from_xml_path(str(models_dir() / path))
        qpos = model.key("home").qpos[model.jnt_qposadr]  # slide joints: one qpos each
        lo, hi = model.jnt_range.T
        assert np.all((lo < qpos) & (qpos < hi)), path


def test_source_marker_never_collides():
    model = mujoco.MjModel.from_xml_path(str(models_dir() / "source.xml"))
    assert model.nmocap == 1
    np.testing.assert_array_equal(model.geom_contype, 0)
    np.testing.assert_array_equal(model.geom_conaffinity, 0)


def test_an_unstable_model_is_caught(tmp_path, monkeypatch):
    # A motor strong enough to blow up the integration: the check above would report it.
    monkeypatch.chdir(tmp_path)  # MuJoCo logs the warning to ./MUJOCO_LOG.TXT
    model = mujoco.MjModel.from_xml_string(
        '<mujoco><worldbody><body><joint name="x" type="slide"/><geom size="0.1"/></body>'
        '</worldbody><actuator><motor joint="x" gear="1e300" ctrlrange="1 1"/></actuator></mujoco>'
    )
    data = mujoco.MjData(model)
    step_randomly(model, data, duration=0.01)
    assert [warning.split(":")[0] for warning in warnings(data)] == ["mjWARN_BADQACC"]
