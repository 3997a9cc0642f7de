"""Random streams: one per concern, all derived from the scenario seed.

Changing how one concern uses randomness never shifts another's draws. A concern with a seed
key of its own (``sensors.layout_seed``, ``sensors.noise_seed``, ``policy.graph_seed``) falls
back to the scenario seed through :meth:`~masnet_mj.scenario.Scenario.resolved_seed`.
"""

from __future__ import annotations

import numpy as np

# READINGS and LINKS: the network's losses (``network.seed``), one stream per channel.
ROBOTS, SENSORS, NOISE, SOURCES, POLICY, FAULTS, READINGS, LINKS = range(8)


def stream(seed: int, concern: int) -> np.random.Generator:
    """The generator of one concern for a seed."""
    return np.random.default_rng([seed, concern])
