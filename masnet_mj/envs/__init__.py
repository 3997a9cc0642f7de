"""Learning environments on the MuJoCo MAS-net (the optional extra ``masnet-mj[envs]``).

- ``gymnasium.make("masnet_mj/Coverage-v0", scenario=..., **options)``: the whole team in one
  gymnasium environment (:class:`~masnet_mj.envs.coverage.CoverageEnv`); registered when this
  package is imported, or by ``gymnasium.make("masnet_mj.envs:masnet_mj/Coverage-v0")``.
- :func:`parallel_env`: a PettingZoo ``ParallelEnv``, one agent per robot.

Observations, actions, rewards and the episode's end: ``docs/learning.md``.
"""

from __future__ import annotations

from masnet_mj.envs.registration import ENV_ID, register_envs

register_envs()

from masnet_mj.envs.coverage import CoverageEnv  # noqa: E402 - after registering
from masnet_mj.envs.parallel import MasnetParallelEnv, parallel_env  # noqa: E402

__all__ = ["ENV_ID", "CoverageEnv", "MasnetParallelEnv", "parallel_env", "register_envs"]
