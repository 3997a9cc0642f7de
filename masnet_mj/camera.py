"""Offscreen frames of the MuJoCo scene from the arena's ``top_down`` camera.

World-side, beside :mod:`masnet_mj.world` (the safety package also reads the model, through
mink; the plain-numpy parts never import MuJoCo). It renders from a private copy of the state
(robot positions and source markers), so taking a
frame never touches the data the simulation steps.

The OpenGL backend is MuJoCo's: ``MUJOCO_GL`` (``egl`` or ``osmesa`` headless) must be set
before MuJoCo is first imported (the command line picks one for ``--render``).
"""

from __future__ import annotations

import os
import warnings

import mujoco
import numpy as np

from masnet_mj.exceptions import MasnetError
from masnet_mj.world import World

#: The camera in ``models/arena.xml``.
CAMERA = "top_down"


class RenderUnavailable(MasnetError):
    """No OpenGL backend could render offscreen; the message says why in one line."""


def top_down_view(model: mujoco.MjModel) -> tuple[float, float, float, float]:
    """Where the ``top_down`` camera looks from: (x [m], y [m], height [m], fovy [deg]).

    For :func:`masnet_mj.video.to_pixels`, which maps arena points onto its frames.
    """
    cam = model.camera(CAMERA)
    x, y, z = (float(v) for v in cam.pos)
    return x, y, z, float(cam.fovy[0])


def arena_view(arena_size: float = 1.0) -> tuple[float, float, float, float]:
    """:func:`top_down_view` of the arena alone (side ``arena_size`` [m]), without robots."""
    from masnet_mj.world import build_spec

    return top_down_view(build_spec(0, 0, arena_size=arena_size).compile())


class TopDownCamera:
    """Renders the arena from above, robots and source markers where the world has them.

    Args:
        world: The simulated world; only read.
        size: Image side [pixels]; at most the model's offscreen buffer (800).

    Raises:
        RenderUnavailable: If no OpenGL context can be created.
    """

    def __init__(self, world: World, size: int = 480) -> None:
        self.world = world
        model = world.model
        size = min(size, model.vis.global_.offwidth, model.vis.global_.offheight)
        self.size = size
        self.view = top_down_view(model)
        self._data = mujoco.MjData(model)
        try:
            with warnings.catch_warnings():
                # GLFW reports a missing display as warnings before the error we report.
                warnings.simplefilter("ignore")
                self._renderer = mujoco.Renderer(model, size, size)
        except Exception as exc:  # ImportError, mujoco.FatalError, OSError, ... per backend
            backend = os.environ.get("MUJOCO_GL", "glfw")
            reason = str(exc).splitlines()[0] if str(exc) else exc.__class__.__name__
            raise RenderUnavailable(f"no OpenGL backend (MUJOCO_GL={backend}): {reason}") from None
        # Shadows and reflections cost most of a software-rendered frame and show nothing
        # from straight above.
        flags = self._renderer.scene.flags
        for flag in (mujoco.mjtRndFlag.mjRND_SHADOW, mujoco.mjtRndFlag.mjRND_REFLECTION):
            flags[flag] = 0

    def render(self) -> np.ndarray:
        """The current frame. Shape (size, size, 3) uint8, row 0 at the top (y = 1)."""
        world, data = self.world, self._data
        data.qpos[:] = world.data.qpos
        data.mocap_pos[:] = world.data.mocap_pos
        mujoco.mj_kinematics(world.model, data)
        mujoco.mj_camlight(world.model, data)
        self._renderer.update_scene(data, camera=CAMERA)
        return self._renderer.render()

    def close(self) -> None:
        """Free the OpenGL context (explicitly: MuJoCo's finaliser fails at interpreter exit)."""
        renderer, self._renderer = getattr(self, "_renderer", None), None
        if renderer is not None:
            renderer.close()
