"""The gas grid's explicit step: conservative, non-negative, stable where the check says."""

import numpy as np
import pytest

from masnet_mj.fields import gas_grid


@pytest.mark.parametrize("wind", [(0.0, 0.0), (0.2, -0.1), (-0.3, 0.25)])
def test_spread_conserves_gas_without_sources_sinks_and_decay(wind):
    rng = np.random.default_rng(3)
    u = rng.uniform(0.0, 1.0, size=(40, 50))
    hx, hy, dt, diffusion = 1.0 / 50, 1.0 / 40, 0.02, 1e-3
    assert gas_grid.stability_number(diffusion, wind, dt, min(hx, hy)) <= 1.0
    total = u.sum()
    for _ in range(200):
        u = gas_grid.advect(gas_grid.diffuse(u, diffusion, dt, hx, hy), wind, dt, hx, hy)
    assert abs(u.sum() - total) <= 1e-12 * total
    assert u.min() >= 0.0


def test_diffusion_flattens_a_spike_symmetrically():
    u = np.zeros((21, 21))
    u[10, 10] = 1.0
    for _ in range(50):
        u = gas_grid.diffuse(u, 1e-4, 0.02, 0.01, 0.01)
    np.testing.assert_allclose(u, u.T, rtol=0, atol=1e-15)
    np.testing.assert_allclose(u, u[::-1, ::-1], rtol=0, atol=1e-15)
    assert u.max() < 0.2


def test_wind_carries_the_gas_downwind_and_piles_it_on_the_wall():
    u = np.zeros((10, 10))
    u[:, 2] = 1.0
    for _ in range(2000):
        u = gas_grid.advect(u, (0.25, 0.0), 0.02, 0.1, 0.1)
    # 2000 steps of 0.05 cells carry the gas 100 cells: (almost) all of it ends on the wall.
    assert u.sum() == pytest.approx(10.0, rel=1e-12)
    assert u[:, -1].sum() > 0.999 * 10.0


def test_leak_footprint_peaks_at_the_rate_on_the_source():
    xs = ys = (np.arange(11) + 0.5) / 11
    rate = gas_grid.leak_footprint(xs, ys, np.array([[xs[5], ys[5]]]), 0.3, np.array([40.0]))
    assert rate.max() == pytest.approx(0.3)
    assert np.unravel_index(rate.argmax(), rate.shape) == (5, 5)
