"""The gas as a density on the sensor grid: one explicit step of leak, spread and decay.

Plain numpy and scipy. The grid is the sensor grid (:func:`masnet_mj.placement.grid_cell_centres`):
array ``u[r, c]`` is the density [density] in the cell of row r (y) and column c (x), each cell
h_x by h_y [m]. The walls reflect: no gas crosses them, so without sources and decay the total
``sum(u) h_x h_y`` is conserved (to rounding).
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage

# The step's stability bound lives below the scenario layer, which checks it when a scenario is
# built; it is re-exported here, beside the step it bounds.
from masnet_mj.gas_stability import stability_number as stability_number

#: The five-point Laplacian stencils along y (rows) and x (columns), without the 1/h^2.
_D2_ROWS = np.array([[0.0, 1.0, 0.0], [0.0, -2.0, 0.0], [0.0, 1.0, 0.0]])
_D2_COLS = _D2_ROWS.T


def diffuse(u: np.ndarray, diffusion: float, dt: float, hx: float, hy: float) -> np.ndarray:
    """u + D dt laplacian(u), reflecting walls. Shape (ny, nx) -> (ny, nx) [density].

    ``mode="reflect"`` mirrors the edge cell (d c b a | a b c d): the ghost cell equals the edge
    cell, so the flux through each wall is zero and the sum of the update telescopes to 0.
    """
    if diffusion == 0.0:
        return u
    d2y = ndimage.correlate(u, _D2_ROWS, mode="reflect")
    d2x = ndimage.correlate(u, _D2_COLS, mode="reflect")
    return u + diffusion * dt * (d2x / hx**2 + d2y / hy**2)


def advect(u: np.ndarray, wind: tuple[float, float], dt: float, hx: float, hy: float) -> np.ndarray:
    """First-order upwind transport by a uniform wind, in flux form with closed walls.

    The flux through each interior face is the wind times the density upwind of it; the faces
    on the walls carry none, so gas carried to a wall piles up there rather than leaving.

    Args:
        u: Density. Shape (ny, nx) [density].
        wind: (w_x, w_y) [m/s].
        dt: Step [s].
        hx: Cell side along x [m].
        hy: Cell side along y [m].

    Returns:
        The transported density. Shape (ny, nx) [density].
    """
    out = u
    wx, wy = wind
    if wx != 0.0:
        upwind = u[:, :-1] if wx > 0 else u[:, 1:]
        flux = np.zeros((u.shape[0], u.shape[1] + 1))
        flux[:, 1:-1] = wx * upwind
        out = out - dt / hx * (flux[:, 1:] - flux[:, :-1])
    if wy != 0.0:
        upwind = u[:-1, :] if wy > 0 else u[1:, :]
        flux = np.zeros((u.shape[0] + 1, u.shape[1]))
        flux[1:-1, :] = wy * upwind
        out = out - dt / hy * (flux[1:, :] - flux[:-1, :])
    return out


def leak_footprint(
    xs: np.ndarray, ys: np.ndarray, sources: np.ndarray, rate: float, widths: np.ndarray
) -> np.ndarray:
    """The sources' leak rate per cell, sum_j rate exp(-k_j |q - mu_j|^2).

    Args:
        xs: Cell centres along x. Shape (nx,) [m].
        ys: Cell centres along y. Shape (ny,) [m].
        sources: mu_j. Shape (s, 2) [m].
        rate: Peak leak rate of each source [density/s].
        widths: k_j. Shape (s,) [1/m^2].

    Returns:
        Shape (ny, nx) [density/s].
    """
    out = np.zeros((len(ys), len(xs)))
    for (mx, my), k in zip(sources, widths, strict=True):
        out += rate * np.exp(-k * (ys[:, None] - my) ** 2) * np.exp(-k * (xs[None, :] - mx) ** 2)
    return out
