"""The stability bound of the gas grid's explicit step, in one place.

Plain Python. It sits below the scenario layer on purpose: the scenario checks the bound when
it is built (``gas.diffusion``, ``gas.wind`` against ``control.rate`` and ``sensors.grid``),
and :mod:`masnet_mj.fields.gas_grid`, which takes the step, reads the same function, so the
check and the step cannot drift apart.
"""

from __future__ import annotations


def stability_number(diffusion: float, wind: tuple[float, float], dt: float, h: float) -> float:
    """The explicit step's stability number, 4 D dt / h^2 + (|w_x| + |w_y|) dt / h.

    At most 1, every new cell value is a combination of old ones with non-negative weights, so
    the step keeps the gas non-negative and never amplifies it (with no wind this is the usual
    D dt / h^2 <= 1/4 of the 2-D heat equation; with no diffusion, the upwind CFL <= 1).

    Args:
        diffusion: D [m^2/s].
        wind: (w_x, w_y) [m/s].
        dt: Step [s].
        h: The smaller cell side [m].
    """
    return 4.0 * diffusion * dt / h**2 + (abs(wind[0]) + abs(wind[1])) * dt / h
