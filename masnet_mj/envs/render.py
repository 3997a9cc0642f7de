"""The environments' ``rgb_array`` frames: MuJoCo's top-down view with the cells drawn over."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from masnet_mj.camera import TopDownCamera
    from masnet_mj.envs.core import Core


class Renderer:
    """Renders the environment's current state (the OpenGL context is made on first use).

    Args:
        core: The environment's simulation.
        size: Side of a frame [pixels].

    Raises:
        RenderUnavailable: On the first frame, if no OpenGL context can be created (set
            ``MUJOCO_GL=egl`` or ``osmesa`` before MuJoCo is first imported, headless).
    """

    def __init__(self, core: Core, size: int) -> None:
        self.core, self.size = core, size
        self._camera: TopDownCamera | None = None

    def frame(self) -> np.ndarray:
        from masnet_mj.camera import TopDownCamera
        from masnet_mj.video import MODE_COLORS, overlay, pixels_per_metre, to_pixels

        state = self.core.state
        if self._camera is None or self._camera.world is not self.core.sim.world:
            self.close()  # a reset with a new seed builds a new world
            self._camera = TopDownCamera(self.core.sim.world, self.size)
        camera = self._camera
        image = camera.render()
        if state is None:
            return image
        cells = state.cells
        view, side = camera.view, camera.size
        pixel_cells = None if cells is None else [to_pixels(c, view, side) for c in cells]
        colors = [MODE_COLORS[0]] * len(state.positions)
        radius = 1.3 * self.core.sim.world.hull_radius * pixels_per_metre(view, side)
        return overlay(image, pixel_cells, to_pixels(state.positions, view, side), colors, radius)

    def close(self) -> None:
        if self._camera is not None:
            self._camera.close()
            self._camera = None
