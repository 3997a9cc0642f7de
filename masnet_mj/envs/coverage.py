"""``masnet_mj/Coverage-v0``: a gymnasium environment that controls the whole team.

One step is one control tick. The action is every robot's target, shape (n, 2) [m] in the
arena; the observation is every robot's view (:mod:`masnet_mj.envs.observations`), a dict of
arrays with the robots on the first axis; the reward and the episode's end are
:class:`~masnet_mj.envs.core.Core`'s.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces

from masnet_mj.envs.core import check_render_mode, make_core
from masnet_mj.envs.observations import ObservationShape
from masnet_mj.envs.render import Renderer
from masnet_mj.scenario import Scenario


def observation_spaces(n: int, size: float, shape: ObservationShape) -> dict[str, spaces.Space]:
    """The bounds of each component for ``n`` robots (``n = ()`` for one robot's)."""
    lead = (n,) if n else ()
    k, cells = shape.neighbours, shape.map_cells
    f32, inf = np.float32, np.inf
    return {
        "position": spaces.Box(0.0, size, (*lead, 2), f32),
        "velocity": spaces.Box(-inf, inf, (*lead, 2), f32),
        "neighbours": spaces.Box(-size, size, (*lead, k, 2), f32),
        "neighbour_mask": spaces.Box(0.0, 1.0, (*lead, k), f32),
        "workload": spaces.Box(0.0, inf, lead, f32),
        "neighbour_workloads": spaces.Box(0.0, inf, (*lead, k), f32),
        "local_map": spaces.Box(0.0, inf, (*lead, cells, cells), f32),
    }


class CoverageEnv(gymnasium.Env[dict[str, np.ndarray], np.ndarray]):
    """The MAS-net as a gymnasium environment; see the package's documentation.

    Args:
        scenario: A shipped scenario's name, a TOML path, or a Scenario.
        render_mode: None or ``"rgb_array"`` (MuJoCo's top-down frame, the cells drawn over).
        render_size: Side of a rendered frame [pixels].
        options: :func:`~masnet_mj.envs.core.make_core`'s: ``overrides``, ``duration``,
            ``safety``, ``h2_weight``, ``neighbours``, ``map_cells``, ``map_side``,
            ``comm_radius``.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}  # noqa: RUF012 - gymnasium's

    def __init__(
        self,
        scenario: str | Path | Scenario = "paper-static-cvt",
        *,
        render_mode: str | None = None,
        render_size: int = 240,
        **options: Any,
    ) -> None:
        check_render_mode(render_mode)
        self.core = make_core(scenario, **options)
        self.render_mode = render_mode
        self._renderer = Renderer(self.core, render_size) if render_mode else None
        n, size = self.core.n, self.core.size
        spaces_of = observation_spaces(n, size, self.core.shape)
        self.observation_space = spaces.Dict(spaces_of)  # type: ignore[assignment]
        self.action_space = spaces.Box(0.0, size, (n, 2), np.float32)
        self._first = True

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        """A new episode. ``seed``: the scenario's master seed for it (start, sensors, graph,
        streams); without one, the first episode runs the scenario's own seed and later ones
        seeds drawn from the environment's generator (seeded by the last ``seed`` given)."""
        super().reset(seed=seed)
        run_seed = seed
        if seed is None and not self._first:
            run_seed = int(self.np_random.integers(2**31))
        self._first = False
        observation = self.core.reset(run_seed)
        state = self.core.state
        assert state is not None
        return observation, {"tick": 0, "h1": state.h1, "h2": state.h2}

    def step(
        self, action: np.ndarray
    ) -> tuple[dict[str, np.ndarray], float, bool, bool, dict[str, Any]]:
        """One control tick with every robot driving to its target in ``action``."""
        result = self.core.step(action)
        return result.observation, result.reward, result.terminated, result.truncated, result.info

    def render(self) -> np.ndarray | None:  # type: ignore[override]
        """The current top-down frame, shape (size, size, 3) uint8; None without render_mode."""
        if self._renderer is None:
            return None
        return self._renderer.frame()

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
        super().close()


__all__ = ["CoverageEnv", "observation_spaces"]
