"""Today's field: static or moving Gaussian plumes that nobody removes (paper section 4)."""

from __future__ import annotations

import numpy as np

from masnet_mj.field import FieldSnapshot, sensor_readings
from masnet_mj.fields.base import DensitySample, FieldModel


class AnalyticField(FieldModel):
    """phi(q) = sum_j A_j exp(-k_j |q - mu_j|^2) at the sources' current positions.

    Reads exactly as :func:`masnet_mj.field.sensor_readings`, so runs are bit-identical to the
    loop that called it directly.

    Args:
        sensors: Sensor positions. Shape (m, 2) [m].
        amplitudes: A_j. Shape (s,) [density].
        decays: k_j. Shape (s,) [1/m^2].
        threshold: s0 [density].
        noise_std: Standard deviation of the reading noise [density].
        sources_move: Whether the sources move (the field then changes every tick).
    """

    def __init__(
        self,
        sensors: np.ndarray,
        amplitudes: np.ndarray,
        decays: np.ndarray,
        threshold: float,
        noise_std: float = 0.0,
        sources_move: bool = False,
    ) -> None:
        self.sensors = sensors
        self.amplitudes = amplitudes
        self.decays = decays
        self.threshold = threshold
        self.noise_std = noise_std
        self.sources_move = sources_move
        self.static = not sources_move and noise_std == 0.0

    def read(self, sources: np.ndarray, noise_rng: np.random.Generator | None) -> np.ndarray:
        noise = self.noise_std if noise_rng is not None else 0.0
        return sensor_readings(
            self.sensors, sources, self.amplitudes, self.decays, self.threshold, noise, noise_rng
        )

    def snapshot(self, sources: np.ndarray, tick: int) -> DensitySample | None:
        if tick == 0 or self.sources_move:
            return FieldSnapshot(sources, self.amplitudes, self.decays)
        return None
