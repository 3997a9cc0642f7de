"""Divergence: a run whose state is no longer finite, or whose robots left the arena. Plain numpy.

An unstable physics step (a large ``control.kp`` or force limit for the time step, a control
period of several seconds) sends robots through the walls or to infinity; a field that
overflows (``field.amplitude = 1e308``) makes H1 and H2 infinite. Either is found on the tick it
happens, and the run stops there with one line naming the likely cause.
"""

from __future__ import annotations

import math

import numpy as np

from masnet_mj.tick import TickState


def divergence(state: TickState, arena_size: float, hull_radius: float) -> str | None:
    """Why the run cannot go on from ``state``, in one line; None while it is sound."""
    if _surely_sound(state, arena_size, hull_radius):
        return None
    return _cause(state, arena_size, hull_radius)


def _surely_sound(state: TickState, arena_size: float, hull_radius: float) -> bool:
    """A quick test, called every tick, that can only err on the side of "maybe not sound".

    min and max are NaN when any entry is, and a comparison with NaN is False, so two
    reductions check the positions' finiteness and the walls at once; a finite sum means finite
    terms (a sum that overflows only sends the state to the full check of :func:`_cause`).
    """
    p = state.positions
    # (ufunc reduces over every axis: what ndarray.min, .max and .sum call, without their
    # Python wrappers.)
    low, high, add = np.minimum.reduce, np.maximum.reduce, np.add.reduce
    if p.size and not (
        low(p, axis=None) >= -hull_radius and high(p, axis=None) <= arena_size + hull_radius
    ):
        return False
    total = (
        add(state.velocities, axis=None)
        + add(state.sources, axis=None)
        + add(state.partition.masses, axis=None)
        + state.h1
        + state.h2
        + state.mean_centroid_distance
    )
    return math.isfinite(total)


def _cause(state: TickState, arena_size: float, hull_radius: float) -> str | None:
    """The full check of :func:`divergence`, in the order its messages take precedence."""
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
