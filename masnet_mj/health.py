"""Divergence: a run whose state is no longer finite, or whose robots left the arena. Plain numpy.

An unstable physics step (a large ``control.kp`` or force limit for the time step, a control
period of several seconds) sends robots through the walls or to infinity; a field that
overflows (``field.amplitude = 1e308``) makes H1 and H2 infinite. Either is found on the tick it
happens, and the run stops there with one line naming the likely cause.
"""

from __future__ import annotations

import numpy as np

from masnet_mj.tick import TickState


def divergence(state: TickState, arena_size: float, hull_radius: float) -> str | None:
    """Why the run cannot go on from ``state``, in one line; None while it is sound."""
    t = f"at t = {state.time:g} s"
    if not (np.all(np.isfinite(state.positions)) and np.all(np.isfinite(state.velocities))):
        return (
            f"robot state is not finite {t}: the physics is unstable; lower control.kp, "
            "control.force_limit or control.timestep"
        )
    # MuJoCo's joint limits are soft: a robot may press a hull radius past its joint range into
    # the wall. Beyond the walls themselves it has gone through them.
    outside = (state.positions < -hull_radius) | (state.positions > arena_size + hull_radius)
    if np.any(outside):
        robot = int(np.flatnonzero(outside.any(axis=1))[0])
        x, y = state.positions[robot]
        return (
            f"robot {robot} left the arena {t} at ({x:.3g}, {y:.3g}): the physics is unstable; "
            "lower control.kp, control.force_limit or control.timestep"
        )
    if not np.all(np.isfinite(state.sources)):
        return f"source positions are not finite {t}: check sources.speed and sources.drift_time"
    measured = (state.h1, state.h2, state.mean_centroid_distance)
    if not (np.all(np.isfinite(measured)) and np.all(np.isfinite(state.partition.masses))):
        return (
            f"H1 or H2 is not finite {t}: the field overflows; lower field.amplitude, "
            "sources.amplitudes or sensors.noise_std"
        )
    return None
