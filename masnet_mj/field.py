"""The gas density field phi(q) and what the static sensors read of it (paper section 4).

Plain numpy; positions are in arena coordinates [m] on the unit square V = (0, 1)^2.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np


def density(
    points: np.ndarray, sources: np.ndarray, amplitudes: np.ndarray, decays: np.ndarray
) -> np.ndarray:
    """Sum of Gaussian plumes, phi(q) = sum_j A_j exp(-k_j |q - mu_j|^2).

    The one evaluation of the field: the sensors' readings and the exact baseline's quadrature
    (:class:`masnet_mj.exact.Plumes`) both call it.

    Args:
        points: Query positions q. Shape (m, 2) [m].
        sources: Source positions mu_j. Shape (s, 2) [m].
        amplitudes: A_j. Shape (s,) [density].
        decays: k_j. Shape (s,) [1/m^2].

    Returns:
        phi(q). Shape (m,) [density].
    """
    points = np.asarray(points, dtype=float)
    out = np.zeros(len(points))
    # One source at a time, in order: a matrix product may fuse the multiply-adds and round
    # differently, and the readings' last bits, so whole runs, depend on this arithmetic.
    for mu, a, k in zip(np.asarray(sources, dtype=float), amplitudes, decays, strict=True):
        d2 = (points[:, 0] - mu[0]) ** 2 + (points[:, 1] - mu[1]) ** 2
        out += a * np.exp(-k * d2)
    return out


def threshold(values: np.ndarray, s0: float) -> np.ndarray:
    """Readings below the detection threshold s0 read 0 (paper section 4).

    Args:
        values: Raw readings. Shape (m,) [density].
        s0: Threshold [density].

    Returns:
        Thresholded readings. Shape (m,) [density].
    """
    return np.where(values >= s0, values, 0.0)


def sensor_readings(
    sensors: np.ndarray,
    sources: np.ndarray,
    amplitudes: np.ndarray,
    decays: np.ndarray,
    s0: float,
    noise_std: float = 0.0,
    rng: np.random.Generator | None = None,
) -> np.ndarray:
    """What each sensor reports: phi at its position, plus optional Gaussian noise, thresholded.

    Noise is added before the threshold, so a reading is never negative.

    Args:
        sensors: Sensor positions. Shape (m, 2) [m].
        sources: Source positions. Shape (s, 2) [m].
        amplitudes: Shape (s,) [density].
        decays: Shape (s,) [1/m^2].
        s0: Detection threshold [density].
        noise_std: Standard deviation of the additive reading noise [density].
        rng: Generator for the noise; required when ``noise_std > 0``.

    Returns:
        Readings. Shape (m,) [density].
    """
    values = density(sensors, sources, amplitudes, decays)
    if noise_std > 0.0:
        if rng is None:
            raise ValueError("noise_std > 0 needs an rng")
        values = values + rng.normal(0.0, noise_std, size=values.shape)
    return threshold(values, s0)


class FieldSnapshot(NamedTuple):
    """The gas density phi as it stands, for observers that draw it.

    Attributes:
        sources: Plume centres mu_j. Shape (s, 2) [m].
        amplitudes: A_j. Shape (s,) [density].
        decays: k_j. Shape (s,) [1/m^2].
    """

    sources: np.ndarray
    amplitudes: np.ndarray
    decays: np.ndarray

    def sample(self, points: np.ndarray) -> np.ndarray:
        """phi at points, before the sensors' threshold. Shape (k, 2) [m] -> (k,) [density]."""
        return density(points, self.sources, self.amplitudes, self.decays)
