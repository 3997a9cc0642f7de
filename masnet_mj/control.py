"""The PD law of eq. 8, turned into saturated motor forces. Plain numpy."""

from __future__ import annotations

import numpy as np


def pd_acceleration(
    position: np.ndarray,
    velocity: np.ndarray,
    target: np.ndarray,
    target_velocity: np.ndarray | float,
    kp: np.ndarray | float,
    kd: float,
) -> np.ndarray:
    """u = kp e + kd de/dt with e = target - p (eq. 8).

    The derivative is taken as de/dt = target_velocity - p_dot with the *known* velocity of the
    reference (zero for a centroid, mink's solved velocity for a safe reference), never by
    differencing the target: a target that jumps between ticks then changes u by kp times the
    jump, never by an impulse.

    Args:
        position: p. Shape (n, 2) [m].
        velocity: p_dot. Shape (n, 2) [m/s].
        target: Reference position. Shape (n, 2) [m].
        target_velocity: Reference velocity. Shape (n, 2) or scalar [m/s].
        kp: Proportional gain, per robot (shape (n,)) or scalar [1/s^2].
        kd: Derivative gain [1/s].

    Returns:
        Commanded acceleration u. Shape (n, 2) [m/s^2].
    """
    kp = np.asarray(kp, dtype=float)
    if kp.ndim == 1:
        kp = kp[:, None]
    return kp * (target - position) + kd * (target_velocity - velocity)


def saturate(force: np.ndarray, limit: float) -> np.ndarray:
    """Scale each robot's force so that no component exceeds the actuator limit.

    Scaling the whole vector (rather than clipping each component) keeps its direction, so a
    saturated robot still heads straight at its target.

    Args:
        force: Shape (n, 2) [N].
        limit: Per-actuator force limit, the motors' ctrlrange [N].

    Returns:
        Shape (n, 2) [N].
    """
    magnitude = np.abs(force)
    # (np.maximum.reduce: what ndarray.max calls, without its Python wrapper.)
    if np.maximum.reduce(magnitude, axis=None, initial=0.0) <= limit:
        # No robot saturates (most ticks): every scale below is exactly 1.0 and the clip keeps
        # every component, so the force is returned as it is. (NaN fails the test.)
        return force
    peak = magnitude.max(axis=1, keepdims=True)
    scale = np.minimum(1.0, limit / np.maximum(peak, 1e-300))
    # The clip only removes the last-bit rounding of the scaling: the result never exceeds limit.
    # (minimum/maximum rather than np.clip: the same result at a third of the call overhead,
    # which counts at 50 Hz.)
    return np.minimum(np.maximum(force * scale, -limit), limit)


def pd_force(
    position: np.ndarray,
    velocity: np.ndarray,
    target: np.ndarray,
    target_velocity: np.ndarray | float,
    kp: np.ndarray | float,
    kd: float,
    mass: np.ndarray | float,
    limit: float,
) -> np.ndarray:
    """Motor force mass * u for the PD law, saturated at the force limit.

    Args:
        mass: Robot masses, shape (n,), (n, 1) or scalar [kg]. Other arguments as in
            :func:`pd_acceleration`.

    Returns:
        Shape (n, 2) [N].
    """
    mass = np.asarray(mass, dtype=float)
    if mass.ndim == 1:
        mass = mass[:, None]
    u = pd_acceleration(position, velocity, target, target_velocity, kp, kd)
    return saturate(mass * u, limit)
