"""How hard the safety layer may push: its limits' gains, derived from the PD law it feeds.

The layer exposes no tuning keys. Every gain follows from the PD law that tracks the
reference (kp, kd), the control period dt, ``max_speed`` and ``min_distance``, by
:func:`derive_tuning`. Plain arithmetic: neither mujoco nor mink is imported here.
"""

from __future__ import annotations

import dataclasses
import math
from typing import NoReturn

import numpy as np

from masnet_mj.exceptions import MasnetError


@dataclasses.dataclass(frozen=True)
class Tuning:
    """The safety layer's tuning; build it with :func:`derive_tuning`.

    Attributes:
        kp: PD proportional gain of eq. 8 [1/s^2].
        kd: PD derivative gain of eq. 8 [1/s].
        dt: Control period, the time a reference is held [s].
        max_speed: Largest reference speed along each axis [m/s].
        min_distance: Smallest gap left between two hull surfaces [m].
        approach_rate: Rate [1/s] at which a reference may close what is left of a gap: speed
            toward another hull <= rate * (gap - min_distance), toward a wall <= rate * (room
            left).
        configuration_gain: mink ConfigurationLimit's gain, in (0, 1].
        collision_gain: mink CollisionAvoidanceLimit's gain, in (0, 1].
        detection_distance: Gap between hull surfaces [m] within which a pair's constraint
            enters the QP.
    """

    kp: float
    kd: float
    dt: float
    max_speed: float
    min_distance: float
    approach_rate: float
    configuration_gain: float
    collision_gain: float
    detection_distance: float

    def approach_fraction(self, gains: np.ndarray) -> np.ndarray:
        """mink's task gain alpha per robot: the fraction of the error closed per period.

        With alpha = kp g dt / (kd + kp g dt) the reference velocity is
        v = kp g (target - p) / (kd + kp g dt), and the PD law tracking r = p + v dt, v gives
        u = kp g (r - p) + kd (v - p') = kp g (target - p) - kd p', exactly eq. 8 toward the
        target. So while no limit binds the layer is transparent, and the policy's gain g (the
        gentler encroach gain) acts as it does without safety.

        Args:
            gains: The policy's factor g on kp per robot. Shape (n,).

        Returns:
            alpha in (0, 1). Shape (n,).
        """
        step = self.kp * np.asarray(gains, dtype=float) * self.dt
        return step / (self.kd + step)


def derive_tuning(
    *, kp: float, kd: float, dt: float, max_speed: float, min_distance: float
) -> Tuning:
    """The layer's gains from the PD law that tracks its reference.

    Let s be what is left of a gap (hull to hull, or a robot to its joint limit) beyond
    min_distance. If the reference lets s close at speed lam * s, the PD law (which follows the
    reference velocity through kd, and r - p = v dt through kp times a policy gain of at most 1)
    closes it as

        s'' + kd s' + (kd + kp dt) lam s = 0,

    overdamped (s never overshoots 0) for lam <= kd^2 / (4 (kd + kp dt)). The approach rate is
    half of that, which leaves room for the zero-order hold of the reference and for a robot held
    back by two pairs at once.

    mink writes every limit on the displacement dq = v dt. ConfigurationLimit bounds it by
    gain * (room left), so its gain is rate * dt. CollisionAvoidanceLimit (mink 1.3) bounds it by
    gain * (gap - min_distance) / dt, a velocity bound of gain * (...) / dt^2, so its gain is
    rate * dt^2 (pinned by test_closing_speed_of_a_pair_is_bounded_by_its_gap in
    tests/test_safety_mink_layer.py). Both are capped at 1, mink's largest.

    A pair that comes into range already closing at w still stops short iff w <= |r_fast| s,
    r_fast the fast root above. Two robots close at most at 2 sqrt(2) max_speed, so pairs
    farther apart than min_distance + that speed / r_fast cannot bind: the detection distance
    (while braking does not saturate the motors).

    Args:
        kp, kd: PD gains [1/s^2], [1/s]; kd > 0 (the PD law follows the reference through it).
        dt: Control period [s].
        max_speed, min_distance: Reference speed cap per axis [m/s]; gap kept [m].

    Raises:
        MasnetError: If kd is not positive, or the gains are too extreme to tune the layer.
    """
    if kd <= 0:
        raise MasnetError("safety.mode = 'mink' needs control.kd > 0")
    try:
        stiffness = kd + kp * dt
        rate = kd**2 / (8.0 * stiffness)
        # The discriminant is kd^2 / 2 in exact arithmetic; the clamp only guards rounding.
        r_fast = 0.5 * (kd + math.sqrt(max(0.0, kd**2 - 4.0 * stiffness * rate)))
        closing = 2.0 * math.sqrt(2.0) * max_speed
        detection = min_distance + closing / r_fast
    except (OverflowError, ZeroDivisionError):
        rate, detection = math.nan, math.nan
    # Absurd gains (kd = 1e308, 1e-300) overflow or underflow; mink needs gains in (0, 1].
    if not (math.isfinite(detection) and rate * dt**2 > 0.0):
        _untunable(kp, kd, max_speed, rate)
    return Tuning(
        kp=kp,
        kd=kd,
        dt=dt,
        max_speed=max_speed,
        min_distance=min_distance,
        approach_rate=rate,
        configuration_gain=min(1.0, rate * dt),
        collision_gain=min(1.0, rate * dt**2),
        detection_distance=detection,
    )


def _untunable(kp: float, kd: float, max_speed: float, rate: float) -> NoReturn:
    raise MasnetError(
        f"control.kd: safety.mode = 'mink' cannot be tuned for kp = {kp:g} /s^2, "
        f"kd = {kd:g} /s, max_speed = {max_speed:g} m/s (approach rate {rate:g} /s)"
    )
