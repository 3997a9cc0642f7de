"""The MuJoCo world: the arena scene, N attached robots and one mocap marker per source.

The module that builds and steps the scene (the safety package reads the compiled model through
mink, the camera renders a copy of it; the plain-numpy parts never import MuJoCo). The scene
is built with :class:`mujoco.MjSpec` by adding copies of ``models/robot.xml`` and
``models/source.xml`` to ``models/arena.xml`` (prefixes ``robot_00/``, ``source_00/``, ... from
:mod:`masnet_mj.naming`; :mod:`masnet_mj.spec_copy` does what ``MjSpec.attach`` would, faster),
compiled once; ids and addresses are cached by name. The model files are the one home of the
physics (timestep, force range); :meth:`World.build` replaces them only when asked.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import mujoco
import numpy as np

from masnet_mj import mujoco_messages
from masnet_mj.model_files import models_dir
from masnet_mj.naming import robot_prefix, source_prefix
from masnet_mj.spec_copy import copy_model

#: Side of the arena that ``models/arena.xml`` describes [m].
MODEL_ARENA_SIZE = 1.0


def build_spec(
    n_robots: int,
    n_sources: int,
    *,
    timestep: float | None = None,
    force_limit: float | None = None,
    arena_size: float = MODEL_ARENA_SIZE,
) -> mujoco.MjSpec:
    """The scene spec: the arena, n_robots copies of the robot and n_sources source markers.

    The physics lives in the model files: ``models/arena.xml`` holds the timestep and
    ``models/robot.xml`` the motors' force range; an argument given here replaces it.

    Args:
        n_robots: Number of robots (prefixes ``robot_00/``, ...).
        n_sources: Number of source markers (mocap bodies ``source_00/marker``, ...).
        timestep: Physics step [s]; None keeps the arena's.
        force_limit: Motor ctrlrange, +-force_limit [N]; None keeps the robot's.
        arena_size: Side of the arena [m]: the walls, floor, light and camera are scaled from
            ``models/arena.xml``'s unit square and each slide joint ranges over [r, size - r].
    """
    folder = models_dir()
    spec = mujoco.MjSpec.from_file(str(folder / "arena.xml"))
    if timestep is not None:
        spec.option.timestep = timestep
    robot = mujoco.MjSpec.from_file(str(folder / "robot.xml"))
    if force_limit is not None:
        for actuator in robot.actuators:
            actuator.ctrlrange = [-force_limit, force_limit]
    # The model files are the 1 m arena; only another size is written over them, so the
    # paper's scenes compile from the files' own numbers.
    if arena_size != MODEL_ARENA_SIZE:
        scale_arena(spec, arena_size / MODEL_ARENA_SIZE)
        radius = float(robot.geom("hull").size[0])
        for joint in robot.joints:
            joint.range = [radius, arena_size - radius]
    # The robot's "home" key would be copied per robot, with every other robot at qpos 0
    # (outside its joint range); the world's start state is set by World.reset instead.
    for key in list(robot.keys):
        robot.delete(key)
    source = mujoco.MjSpec.from_file(str(folder / "source.xml"))
    # Every copy sits at the origin: a robot's slide joints' qpos is then its world position,
    # and a marker's mocap_pos its world position. Robots come first, then markers: the order
    # of bodies and geoms is the order of collision detection. copy_model gives the model that
    # spec.attach would, in time linear in the robots rather than quadratic.
    for i in range(n_robots):
        copy_model(spec, robot, robot_prefix(i))
    for j in range(n_sources):
        copy_model(spec, source, source_prefix(j))
    return spec


def scale_arena(spec: mujoco.MjSpec, factor: float) -> None:
    """Stretch the arena's floor, walls, light and camera in the plane by ``factor``.

    Positions scale in x and y (the camera and light also in height, so the camera's fixed
    field of view frames the whole arena); the walls' lengths scale, their thickness and
    height do not.
    """
    for geom in spec.worldbody.geoms:
        geom.pos[:2] = geom.pos[:2] * factor
        if geom.name.endswith("_collision"):
            geom.size[0] = geom.size[0] * factor  # the plane's drawn half-length
        elif geom.name == "floor":
            geom.size[:2] = geom.size[:2] * factor
        else:  # a wall box: its long half-side is the half side plus the corner overlap
            long, short = (0, 1) if geom.size[0] > geom.size[1] else (1, 0)
            geom.size[long] = geom.size[long] + MODEL_ARENA_SIZE / 2 * (factor - 1)
            # The wall stays outside the arena: its centre is a half-thickness beyond the side.
            if geom.pos[short] > 0:
                geom.pos[short] = MODEL_ARENA_SIZE * factor + geom.size[short]
            else:
                geom.pos[short] = -geom.size[short]
    for item in (*spec.worldbody.lights, *spec.worldbody.cameras):
        item.pos = item.pos * factor


@dataclass
class World:
    """A compiled scene and its cached ids.

    Attributes:
        model: The compiled model.
        data: Its data.
        qpos_adr: qpos addresses of (slide_x, slide_y) per robot. Shape (n, 2) int.
        dof_adr: qvel addresses per robot. Shape (n, 2) int.
        actuator_ids: (force_x, force_y) actuator ids per robot. Shape (n, 2) int.
        mocap_ids: Mocap index per source. Shape (s,) int.
        hull_geom_ids: Collision geom id per robot. Shape (n,) int.
        masses: Robot masses. Shape (n,) [kg].
        hull_radius: Hull radius [m].
        force_limit: Motor limit [N].
        contact_count: Robot-robot contacts summed over every physics step so far.
    """

    model: mujoco.MjModel
    data: mujoco.MjData
    qpos_adr: np.ndarray
    dof_adr: np.ndarray
    actuator_ids: np.ndarray
    mocap_ids: np.ndarray
    hull_geom_ids: np.ndarray
    masses: np.ndarray
    hull_radius: float
    force_limit: float
    contact_count: int = 0
    #: The hulls' (contype, conaffinity) as compiled; a fault that removes a robot zeroes its
    #: own, and :meth:`reset` restores them, so that every run starts with the same scene.
    _hull_collision: np.ndarray | None = field(default=None, init=False, repr=False)

    def __post_init__(self) -> None:
        hulls = self.hull_geom_ids
        self._hull_collision = np.stack(
            [self.model.geom_contype[hulls].copy(), self.model.geom_conaffinity[hulls].copy()]
        )

    @classmethod
    def build(
        cls,
        robot_positions: np.ndarray,
        source_positions: np.ndarray,
        *,
        timestep: float | None = None,
        force_limit: float | None = None,
        arena_size: float = MODEL_ARENA_SIZE,
    ) -> World:
        """Compile the scene with robots and sources at rest at the given positions.

        Args:
            robot_positions: Shape (n, 2) [m].
            source_positions: Shape (s, 2) [m].
            timestep: Physics step [s]; None keeps ``models/arena.xml``'s.
            force_limit: Motor limit [N]; None keeps ``models/robot.xml``'s.
            arena_size: Side of the arena [m] (``arena.size``).
        """
        # Before anything MuJoCo does: its warnings go to the runs, not MUJOCO_LOG.TXT.
        mujoco_messages.install()
        n, s = len(robot_positions), len(source_positions)
        spec = build_spec(n, s, timestep=timestep, force_limit=force_limit, arena_size=arena_size)
        model = spec.compile()
        name = mujoco.mj_name2id
        obj = mujoco.mjtObj
        joints = np.array(
            [
                [name(model, obj.mjOBJ_JOINT, f"{robot_prefix(i)}slide_{axis}") for axis in "xy"]
                for i in range(n)
            ]
        )
        actuators = np.array(
            [
                [name(model, obj.mjOBJ_ACTUATOR, f"{robot_prefix(i)}force_{axis}") for axis in "xy"]
                for i in range(n)
            ]
        )
        bodies = [name(model, obj.mjOBJ_BODY, f"{robot_prefix(i)}base") for i in range(n)]
        hulls = np.array([name(model, obj.mjOBJ_GEOM, f"{robot_prefix(i)}hull") for i in range(n)])
        markers = [name(model, obj.mjOBJ_BODY, f"{source_prefix(j)}marker") for j in range(s)]
        world = cls(
            model=model,
            data=mujoco.MjData(model),
            qpos_adr=model.jnt_qposadr[joints],
            dof_adr=model.jnt_dofadr[joints],
            actuator_ids=actuators,
            mocap_ids=model.body_mocapid[markers].astype(int),
            hull_geom_ids=hulls,
            masses=model.body_subtreemass[bodies].copy(),
            hull_radius=float(model.geom_size[hulls[0], 0]) if n else 0.0,
            # The motors are symmetric, +-force_limit; without robots there are none.
            force_limit=float(model.actuator_ctrlrange[actuators[0, 0], 1]) if n else 0.0,
        )
        world.reset(robot_positions, source_positions)
        return world

    @property
    def n_robots(self) -> int:
        return len(self.qpos_adr)

    def reset(self, robot_positions: np.ndarray, source_positions: np.ndarray) -> None:
        """Robots at rest at the given positions (zero velocity and acceleration), every hull
        colliding as compiled."""
        hulls = self.hull_geom_ids
        assert self._hull_collision is not None  # set in __post_init__
        self.model.geom_contype[hulls], self.model.geom_conaffinity[hulls] = self._hull_collision
        mujoco.mj_resetData(self.model, self.data)
        self.contact_count = 0
        self.data.qpos[self.qpos_adr] = robot_positions
        self.set_sources(source_positions)
        mujoco.mj_forward(self.model, self.data)

    @property
    def time(self) -> float:
        """Simulated time [s]."""
        return float(self.data.time)

    def positions(self) -> np.ndarray:
        """Robot positions. Shape (n, 2) [m]."""
        return self.data.qpos[self.qpos_adr]  # a fancy index: already a copy

    def velocities(self) -> np.ndarray:
        """Robot velocities. Shape (n, 2) [m/s]."""
        return self.data.qvel[self.dof_adr]  # a fancy index: already a copy

    def set_sources(self, positions: np.ndarray) -> None:
        """Move the source markers. Shape (s, 2) [m]."""
        if len(self.mocap_ids):
            self.data.mocap_pos[self.mocap_ids, :2] = positions

    def step(self, force: np.ndarray, n_steps: int) -> None:
        """Hold the motor forces for n_steps physics steps.

        Robot-robot contacts are counted at every step: after ``mj_step``, ``data.contact``
        holds the contacts its collision detection found. One ``mj_step`` per step rather
        than ``nstep=n_steps`` with a control callback that counts them: the same states to
        the bit, and no process-global callback that two worlds in two threads would swap
        under each other.

        Args:
            force: Shape (n, 2) [N]; MuJoCo clamps it to ctrlrange as well.
            n_steps: Number of physics steps.
        """
        model, data = self.model, self.data
        data.ctrl[self.actuator_ids] = force
        for _ in range(n_steps):
            mujoco.mj_step(model, data)
            if data.ncon:
                self.contact_count += self.robot_contacts()

    def robot_contacts(self) -> int:
        """Robot-robot contacts in the current state."""
        ncon = self.data.ncon
        if ncon == 0:
            return 0
        geoms = self.data.contact.geom[:ncon]
        is_hull = np.isin(geoms, self.hull_geom_ids)
        return int(np.count_nonzero(is_hull[:, 0] & is_hull[:, 1]))

    def warnings(self) -> list[str]:
        """MuJoCo warnings raised so far, as ``"NAME: count"``."""
        out = []
        for kind in range(int(mujoco.mjtWarning.mjNWARNING)):
            count = int(self.data.warning[kind].number)
            if count:
                out.append(f"{mujoco.mjtWarning(kind).name}: {count}")
        return out
