"""Registers ``masnet_mj/Coverage-v0`` with gymnasium, when :mod:`masnet_mj.envs` is imported.

gymnasium 1.x has no plug-in entry points (0.x's ``gymnasium.envs`` group is gone); its own way
to find an environment without an import first is the module prefix of the id:
``gymnasium.make("masnet_mj.envs:masnet_mj/Coverage-v0")`` imports this package, which
registers the id.
"""

from __future__ import annotations

#: The environment's gymnasium id.
ENV_ID = "masnet_mj/Coverage-v0"


def register_envs() -> None:
    """Register the environment (once; later calls do nothing)."""
    from gymnasium.envs.registration import register, registry

    if ENV_ID not in registry:
        register(id=ENV_ID, entry_point="masnet_mj.envs.coverage:CoverageEnv")
