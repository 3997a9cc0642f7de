"""Field models: what the sensors read, and how the gas changes (``[gas] model``).

- :class:`AnalyticField` (``"analytic"``, the default): the paper's Gaussian plumes, static or
  moving with the sources, never removed.
- :class:`NeutralizationField` (``"neutralization"``): the gas is a density on the sensor grid
  that leaks, spreads, decays and is sprayed away by the robots.

:func:`make_field_model` builds the scenario's; :class:`JobMeter` measures the job of cleaning.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from masnet_mj.fields.analytic import AnalyticField
from masnet_mj.fields.base import FieldModel
from masnet_mj.fields.job import JobMeter
from masnet_mj.fields.neutralization import (
    GasParameters,
    GridSnapshot,
    NeutralizationField,
    initial_plumes,
)

if TYPE_CHECKING:
    from masnet_mj.scenario import Scenario


def make_field_model(scenario: Scenario, sensors: np.ndarray) -> FieldModel:
    """The scenario's field model (``gas.model``).

    Args:
        scenario: A validated scenario.
        sensors: Sensor positions, as :func:`masnet_mj.layout.sensor_positions`. Shape (m, 2) [m].
    """
    s = scenario
    amplitudes = np.array(s.source_amplitudes())
    decays = np.array(s.source_decays())
    sources = np.array(s.sources.positions, dtype=float)
    if s.gas.model == "analytic":
        moving = not (s.sources.motion == "static" or s.sources.speed == 0.0)
        return AnalyticField(
            sensors, amplitudes, decays, s.field.threshold, s.sensors.noise_std, moving
        )
    g = s.gas
    initial = (
        initial_plumes(sensors, sources, amplitudes, decays) if g.initial == "plumes" else None
    )
    params = GasParameters(
        leak_rate=g.leak_rate,
        leak_until=g.leak_until,
        diffusion=g.diffusion,
        wind=g.wind,
        decay_rate=g.decay_rate,
        spray_rate=g.spray_rate,
        spray_radius=g.spray_radius,
        tank=g.tank,
    )
    return NeutralizationField(
        s.sensors.grid,
        s.arena_size,
        params,
        s.field.threshold,
        s.sensors.noise_std,
        initial,
        decays,
        s.robots.count,
        rate=s.control.rate,
    )


__all__ = [
    "AnalyticField",
    "FieldModel",
    "GasParameters",
    "GridSnapshot",
    "JobMeter",
    "NeutralizationField",
    "initial_plumes",
    "make_field_model",
]
