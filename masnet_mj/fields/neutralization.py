"""Gas that leaks, spreads, decays and is neutralized by the robots' spray (``gas.model =
"neutralization"``).

The gas is a density u [density] on the sensor grid (:mod:`~masnet_mj.fields.gas_grid`). Each
control period dt, in this order:

1. the sources leak: ``u += dt L exp(-k_j |q - mu_j|^2)`` in each of the first
   k(``gas.leak_until``) periods (:func:`masnet_mj.schedule.tick_of`: 250 for 5 s at 50 Hz);
2. the gas spreads: diffusion D (explicit five-point step, reflecting walls), then a uniform
   wind w (first-order upwind, closed walls);
3. it decays: ``u *= exp(-lambda dt)``;
4. each working robot, in index order, sprays up to ``R dt`` of neutralizer [density m^2] (its
   tank permitting) over the cells whose centres lie within the spray radius r of it, and
   removes that much gas there, in proportion to the gas in each cell, never below 0.

The sensors read u at their cells, plus noise, thresholded as the analytic field. Plain numpy
and scipy; the models, units and keys are in ``docs/mission.md``.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np

from masnet_mj.field import density, threshold
from masnet_mj.fields import gas_grid
from masnet_mj.fields.base import FieldModel
from masnet_mj.schedule import tick_of
from masnet_mj.tick import DensitySample


class GasParameters(NamedTuple):
    """The rates of :class:`NeutralizationField`, in the units of the ``[gas]`` keys."""

    leak_rate: float  #: L [density/s], each source's peak
    leak_until: float | None  #: [s]; None: the sources leak for the whole run
    diffusion: float  #: D [m^2/s]
    wind: tuple[float, float]  #: (w_x, w_y) [m/s]
    decay_rate: float  #: lambda [1/s]
    spray_rate: float  #: R [density m^2/s] per robot
    spray_radius: float  #: r [m]
    tank: float | None  #: [density m^2] per robot; None: unlimited


class GridSnapshot(NamedTuple):
    """The gas grid at one tick, drawn by the recorder (nearest cell).

    Attributes:
        sources: Source positions. Shape (s, 2) [m].
        gas: Density per cell. Shape (ny, nx) [density].
        size: Side of the arena [m].
    """

    sources: np.ndarray
    gas: np.ndarray
    size: float
    #: The gas changes without the sources moving: the recorder redraws it every frame.
    evolving: bool = True

    def sample(self, points: np.ndarray) -> np.ndarray:
        """u at the cells holding ``points``. Shape (k, 2) [m] -> (k,) [density]."""
        ny, nx = self.gas.shape
        # A point on the far wall (x = size) belongs to the last cell, not one beyond it.
        c = np.clip((points[:, 0] * (nx / self.size)).astype(int), 0, nx - 1)
        r = np.clip((points[:, 1] * (ny / self.size)).astype(int), 0, ny - 1)
        return self.gas[r, c]


class NeutralizationField(FieldModel):
    """The evolving gas of the module docstring.

    Args:
        grid: Sensors along x and y, (nx, ny).
        size: Side of the arena [m].
        params: Rates and spray.
        threshold: s0 [density].
        noise_std: Standard deviation of the reading noise [density].
        initial: Density at time 0, in sensor order, or None for no gas. Shape (nx ny,).
        widths: Leak footprint k_j of each source. Shape (s,) [1/m^2].
        n_robots: Robots (each with its own tank and tally).
        rate: Control rate [Hz]: the leak lasts ``tick_of(leak_until, rate)`` periods, counted
            as whole periods (a clock summing dt would read 4.999999999999981 after 250
            periods of 0.02 s and leak a 251st).
    """

    evolves = True

    def __init__(
        self,
        grid: tuple[int, int],
        size: float,
        params: GasParameters,
        threshold: float,
        noise_std: float,
        initial: np.ndarray | None,
        widths: np.ndarray,
        n_robots: int,
        *,
        rate: float,
    ) -> None:
        nx, ny = grid
        self.shape = (ny, nx)
        self.size = size
        self.hx, self.hy = size / nx, size / ny
        self.cell_area = self.hx * self.hy
        self.xs = (np.arange(nx) + 0.5) * self.hx
        self.ys = (np.arange(ny) + 0.5) * self.hy
        self.params = params
        self.threshold = threshold
        self.noise_std = noise_std
        self.initial = np.zeros(self.shape) if initial is None else initial.reshape(self.shape)
        self.widths = widths
        self.n_robots = n_robots
        #: Control periods that leak; None: every one.
        self.leak_periods = None if params.leak_until is None else tick_of(params.leak_until, rate)
        self.reset(np.zeros((len(widths), 2)))

    def reset(self, sources: np.ndarray) -> None:
        self.gas = self.initial.copy()
        self.periods = 0  # control periods advanced this run
        self.used = np.zeros(self.n_robots)
        self.gas_initial = self.total()

    def total(self) -> float:
        """Gas in the arena, the integral of u [density m^2]."""
        return float(self.gas.sum() * self.cell_area)

    def read(self, sources: np.ndarray, noise_rng: np.random.Generator | None) -> np.ndarray:
        values = self.gas.ravel()  # row-major (ny, nx): the sensors' order
        if self.noise_std > 0.0 and noise_rng is not None:
            values = values + noise_rng.normal(0.0, self.noise_std, size=values.shape)
        return threshold(values, self.threshold)

    def advance(
        self, dt: float, sources: np.ndarray, robots: np.ndarray, working: np.ndarray
    ) -> None:
        p = self.params
        u = self.gas
        if p.leak_rate > 0.0 and (self.leak_periods is None or self.periods < self.leak_periods):
            u = u + dt * gas_grid.leak_footprint(
                self.xs, self.ys, sources, p.leak_rate, self.widths
            )
        u = gas_grid.diffuse(u, p.diffusion, dt, self.hx, self.hy)
        u = gas_grid.advect(u, p.wind, dt, self.hx, self.hy)
        if p.decay_rate > 0.0:
            u = u * np.exp(-p.decay_rate * dt)
        # Rounding in the stable step can leave -1e-20 where the gas ran out; gas is never < 0.
        self.gas = np.maximum(u, 0.0)
        for i in np.flatnonzero(working):
            self._spray(int(i), robots[i], dt)
        self.periods += 1

    def _spray(self, robot: int, position: np.ndarray, dt: float) -> None:
        """Robot ``robot`` removes up to R dt of gas within its spray radius."""
        p = self.params
        capacity = p.spray_rate * dt
        if p.tank is not None:
            capacity = min(capacity, max(0.0, p.tank - self.used[robot]))
        dx2 = (self.xs - position[0]) ** 2
        dy2 = (self.ys - position[1]) ** 2
        disc = dy2[:, None] + dx2[None, :] <= p.spray_radius**2
        here = float(self.gas[disc].sum() * self.cell_area)
        if capacity <= 0.0 or here <= 0.0:
            return
        if capacity >= here:
            # Enough to neutralize everything in reach: exactly 0, not a rounding residue.
            self.gas[disc] = 0.0
            self.used[robot] += here
        else:
            self.gas[disc] *= 1.0 - capacity / here
            self.used[robot] += capacity

    def snapshot(self, sources: np.ndarray, tick: int) -> DensitySample | None:
        return GridSnapshot(sources.copy(), self.gas.copy(), self.size)

    def extra(self) -> dict[str, float]:
        return {"gas_remaining": self.total(), "neutralizer_used": float(self.used.sum())}

    def summary(self) -> dict[str, Any]:
        used = self.used
        mean = float(used.mean()) if len(used) else 0.0
        return {
            "gas_initial": self.gas_initial,
            "gas_final": self.total(),
            "neutralizer_used": used.tolist(),
            "neutralizer_used_total": float(used.sum()),
            # Spread of the work: the coefficient of variation (0 when all sprayed alike).
            "neutralizer_used_cv": float(used.std() / mean) if mean > 0 else 0.0,
            "neutralizer_used_range": float(used.max() - used.min()) if len(used) else 0.0,
        }


def initial_plumes(
    sensors: np.ndarray, sources: np.ndarray, amplitudes: np.ndarray, decays: np.ndarray
) -> np.ndarray:
    """The analytic plumes at time 0 as the initial gas. Shape (m, 2) [m] -> (m,) [density]."""
    return density(sensors, sources, amplitudes, decays)
