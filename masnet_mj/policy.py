"""Target selection: Algorithm 1 (CVT) and Algorithm 2 (workload consensus). Plain numpy."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

#: Robot modes, as recorded per tick (their sum is the number of robots encroaching).
MODE_CVT = 0
MODE_ENCROACH = 1


class Targets(NamedTuple):
    """What each robot drives to this tick.

    Attributes:
        positions: Target positions. Shape (n, 2) [m].
        gains: Factor on kp for each robot (1 for CVT, the encroach gain when encroaching).
            Shape (n,).
        modes: MODE_CVT or MODE_ENCROACH. Shape (n,) int.
        leaders: The neighbour m with the largest workload (the robot itself under CVT).
            Shape (n,) int.
    """

    positions: np.ndarray
    gains: np.ndarray
    modes: np.ndarray
    leaders: np.ndarray


def cvt_targets(centroids: np.ndarray) -> Targets:
    """Algorithm 1: every robot drives to its cell's centroid.

    Args:
        centroids: p_i*. Shape (n, 2) [m].
    """
    n = len(centroids)
    return Targets(
        positions=centroids.copy(),
        gains=np.ones(n),
        modes=np.full(n, MODE_CVT),
        leaders=np.arange(n),
    )


def encroach_threshold(own: np.ndarray, busiest: np.ndarray) -> np.ndarray:
    """rho_0 = |M_m - M_i| / M_i (eq. 9), clamped to [0, 1].

    Args:
        own: M_i. Shape (n,).
        busiest: M_m, the largest workload among i's neighbours (i included). Shape (n,).

    Returns:
        rho_0. Shape (n,).
    """
    gap = np.abs(busiest - own)
    # M_i = 0 makes eq. 9 infinite: an idle robot with a busier neighbour always encroaches
    # (rho_0 = 1). With no gap at all (an idle robot among idle neighbours) there is nothing to
    # balance, so rho_0 = 0 and it follows CVT.
    ratio = np.divide(gap, own, out=np.ones_like(gap), where=own > 0.0)
    return np.where(gap > 0.0, np.clip(ratio, 0.0, 1.0), 0.0)


def consensus_targets(
    robots: np.ndarray,
    centroids: np.ndarray,
    masses: np.ndarray,
    adjacency: np.ndarray,
    rng: np.random.Generator,
    encroach_gain: float,
) -> Targets:
    """Algorithm 2: with probability rho_0, drive gently toward the busiest neighbour.

    Args:
        robots: p_i. Shape (n, 2) [m].
        centroids: p_i*. Shape (n, 2) [m].
        masses: M_i. Shape (n,).
        adjacency: Links, a_ii = 1. Shape (n, n) bool.
        rng: Draws rho^i ~ U(0, 1), one per robot per tick whatever the outcome, so the random
            stream does not depend on the branch taken.
        encroach_gain: Factor < 1 on kp toward p_m ("the encroach movement cannot be too fast").
    """
    n = len(robots)
    # Busiest neighbour: argmax over N_i; argmax takes the lowest index on ties.
    neighbour_mass = np.where(adjacency, masses[None, :], -np.inf)
    leaders = np.argmax(neighbour_mass, axis=1)
    rho0 = encroach_threshold(masses, masses[leaders])
    rho = rng.uniform(size=n)
    encroach = (rho <= rho0) & (leaders != np.arange(n))
    positions = np.where(encroach[:, None], robots[leaders], centroids)
    return Targets(
        positions=positions,
        gains=np.where(encroach, encroach_gain, 1.0),
        modes=np.where(encroach, MODE_ENCROACH, MODE_CVT),
        leaders=np.where(encroach, leaders, np.arange(n)),
    )
