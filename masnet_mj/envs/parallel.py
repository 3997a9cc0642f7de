"""``masnet_mj.envs.parallel_env``: a PettingZoo ``ParallelEnv``, one agent per robot.

Agents are ``"robot_0"``, ``"robot_1"``, ...; each acts with its own target, shape (2,) [m],
and observes its own row of the team's observation (:mod:`masnet_mj.envs.observations`,
without the robots' axis). Agents follow the scenario's faults: a robot that fails leaves
(its termination is True on that step), one that joins later enters ``agents`` when it joins.
Each agent's reward is its share of the team's (:class:`~masnet_mj.envs.core.Core`): the team
reward divided by the number of agents acting on that step.
"""

from __future__ import annotations

import functools
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv

from masnet_mj.envs.core import check_render_mode, make_core
from masnet_mj.envs.coverage import observation_spaces
from masnet_mj.envs.render import Renderer
from masnet_mj.scenario import Scenario


class MasnetParallelEnv(ParallelEnv[str, dict[str, np.ndarray], np.ndarray]):
    """The MAS-net as a PettingZoo parallel environment; options as ``CoverageEnv``'s."""

    metadata: ClassVar[dict[str, Any]] = {
        "render_modes": ["rgb_array"],
        "name": "masnet_mj_coverage_v0",
        "render_fps": 10,
    }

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
        self.size, self.shape = self.core.size, self.core.shape
        self.possible_agents = [f"robot_{i}" for i in range(self.core.n)]
        self.agents: list[str] = []
        self.render_mode = render_mode
        self._renderer = Renderer(self.core, render_size) if render_mode else None
        self._rng = np.random.default_rng()
        self._first = True

    @functools.cache  # noqa: B019 - one space per agent, for the env's lifetime, as PettingZoo asks
    def observation_space(self, agent: str) -> spaces.Dict:
        return spaces.Dict(observation_spaces(0, self.size, self.shape))

    @functools.cache  # noqa: B019
    def action_space(self, agent: str) -> spaces.Box:
        return spaces.Box(0.0, self.size, (2,), np.float32)

    def _split(self, team: dict[str, np.ndarray], agents: list[str]) -> dict[str, dict]:
        index = {agent: int(agent.split("_")[1]) for agent in agents}
        return {a: {k: v[i] for k, v in team.items()} for a, i in index.items()}

    def _active(self) -> list[str]:
        working = self.core.working()
        return [a for i, a in enumerate(self.possible_agents) if working[i]]

    def reset(
        self, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, dict], dict[str, dict]]:
        """A new episode; ``seed`` as ``CoverageEnv.reset``'s."""
        if seed is not None:
            self._rng = np.random.default_rng(seed)
        run_seed = seed
        if seed is None and not self._first:
            run_seed = int(self._rng.integers(2**31))
        self._first = False
        team = self.core.reset(run_seed)
        self.agents = self._active()
        return self._split(team, self.agents), {a: {} for a in self.agents}

    def step(self, actions: dict[str, np.ndarray]) -> tuple[dict, dict, dict, dict, dict]:
        """One control tick; agents missing from ``actions`` hold where they are."""
        state = self.core.state
        assert state is not None
        targets = state.positions.copy()
        for agent, action in actions.items():
            targets[int(agent.split("_")[1])] = action
        acting = list(self.agents)
        result = self.core.step(targets)
        now = self._active()
        share = result.reward / max(1, len(acting))
        ended = result.terminated or result.truncated
        rewards = {a: share for a in acting}
        terminations = {a: result.terminated or a not in now for a in acting}
        truncations = {a: result.truncated for a in acting}
        # Agents that end this step get their last observation; joiners enter with theirs.
        self.agents = [] if ended else now
        observed = list(dict.fromkeys([*acting, *self.agents]))
        observations = self._split(result.observation, observed)
        infos = {a: dict(result.info) for a in observed}
        for agent in self.agents:
            rewards.setdefault(agent, 0.0)
            terminations.setdefault(agent, False)
            truncations.setdefault(agent, False)
        return observations, rewards, terminations, truncations, infos

    def render(self) -> np.ndarray | None:
        return None if self._renderer is None else self._renderer.frame()

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()


def parallel_env(**options: Any) -> MasnetParallelEnv:
    """The PettingZoo parallel environment (options: ``MasnetParallelEnv``'s)."""
    return MasnetParallelEnv(**options)


__all__ = ["MasnetParallelEnv", "parallel_env"]
