"""Motion of the pollution sources: static, drifting, or evading the robots.

Plain numpy. Every motion keeps the sources inside the arena shrunk by a margin, reflecting
their velocity at that boundary.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class SourceMotion:
    """State and parameters of the sources' motion.

    Attributes:
        kind: ``"static"``, ``"drift"`` or ``"evasive"``.
        positions: Current source positions. Shape (s, 2) [m].
        velocities: Current source velocities. Shape (s, 2) [m/s].
        speed: Maximum speed [m/s].
        drift_time: Correlation time of the drift's random velocity [s].
        evade_radius: Robots closer than this push an evasive source away [m].
        low: Lower bound of the allowed box [m].
        high: Upper bound of the allowed box [m].
        rng: Generator of the drift's random forcing.
    """

    kind: str
    positions: np.ndarray
    velocities: np.ndarray
    speed: float
    drift_time: float
    evade_radius: float
    low: float
    high: float
    rng: np.random.Generator

    def step(self, dt: float, robots: np.ndarray) -> np.ndarray:
        """Advance the sources by dt.

        Args:
            dt: Time step [s].
            robots: Robot positions, read by evasive sources. Shape (n, 2) [m].

        Returns:
            The new source positions. Shape (s, 2) [m].
        """
        if self.kind == "static" or self.speed == 0.0:
            return self.positions
        if self.kind == "drift":
            # Ornstein-Uhlenbeck velocity: smooth, with a stationary speed of about `speed`.
            theta = 1.0 / self.drift_time
            noise = self.rng.normal(size=self.velocities.shape)
            self.velocities = (
                self.velocities
                - theta * self.velocities * dt
                + self.speed * np.sqrt(2.0 * theta * dt) * noise
            )
        else:
            self.velocities = self._evasive_velocity(robots)
        self.velocities = _cap_speed(self.velocities, self.speed)
        self.positions, self.velocities = _reflect(
            self.positions + self.velocities * dt, self.velocities, self.low, self.high
        )
        return self.positions

    def _evasive_velocity(self, robots: np.ndarray) -> np.ndarray:
        """Flee from robots within evade_radius, weighted by closeness; stand still otherwise."""
        diff = self.positions[:, None, :] - robots[None, :, :]  # (s, n, 2)
        dist = np.linalg.norm(diff, axis=2)
        near = dist < self.evade_radius
        # Weight 1 at contact fading to 0 at the radius; the distance guard avoids 0/0 for a
        # robot exactly on a source.
        weight = np.where(near, 1.0 - dist / self.evade_radius, 0.0) / np.maximum(dist, 1e-9)
        push = np.einsum("sn,snd->sd", weight, diff)
        norm = np.linalg.norm(push, axis=1, keepdims=True)
        direction = np.divide(push, norm, out=np.zeros_like(push), where=norm > 1e-12)
        return self.speed * direction


def make_source_motion(
    kind: str,
    positions: np.ndarray,
    *,
    speed: float,
    drift_time: float,
    evade_radius: float,
    margin: float,
    rng: np.random.Generator,
    size: float = 1.0,
) -> SourceMotion:
    """Start a source motion at rest at the given positions.

    The scenario checks that moving sources start inside [margin, size - margin]^2.
    """
    low, high = margin, size - margin
    positions = np.array(positions, dtype=float)
    return SourceMotion(
        kind=kind,
        positions=positions,
        velocities=np.zeros_like(positions),
        speed=speed,
        drift_time=drift_time,
        evade_radius=evade_radius,
        low=low,
        high=high,
        rng=rng,
    )


def _cap_speed(v: np.ndarray, vmax: float) -> np.ndarray:
    norm = np.linalg.norm(v, axis=1, keepdims=True)
    scale = np.minimum(1.0, vmax / np.maximum(norm, 1e-12))
    return v * scale


def _reflect(
    p: np.ndarray, v: np.ndarray, low: float, high: float
) -> tuple[np.ndarray, np.ndarray]:
    """Mirror positions that left [low, high] back inside and flip that velocity component."""
    p, v = p.copy(), v.copy()
    below, above = p < low, p > high
    p[below] = 2 * low - p[below]
    p[above] = 2 * high - p[above]
    v[below | above] *= -1.0
    return np.clip(p, low, high), v
