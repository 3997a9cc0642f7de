"""The exact-boundary baseline: quadrature over polygons, and its converged configuration."""

import numpy as np
import pytest
from scipy.special import erf

from masnet_mj.exact import Plumes, Quadrature, exact_partition, polygon_moments
from masnet_mj.field import density
from masnet_mj.scenario import load_scenario
from masnet_mj.simulation import Simulation
from masnet_mj.voronoi import bounded_voronoi

PAPER_SOURCES = np.array([[0.3, 0.3], [0.3, 0.7], [0.7, 0.3], [0.7, 0.7]])
A, K = np.full(4, 0.6), np.full(4, 10.0)


def _gaussian_box_moments(box, mu, a, k):
    """Integral of a exp(-k |q - mu|^2) and of its x and y moments over a box, in closed form."""
    (x0, y0), (x1, y1) = box
    root = np.sqrt(k)

    def mass_1d(lo, hi, m):
        return np.sqrt(np.pi) / (2 * root) * (erf(root * (hi - m)) - erf(root * (lo - m)))

    def first_1d(lo, hi, m):  # integral of x exp(-k (x - m)^2)
        return m * mass_1d(lo, hi, m) - (
            np.exp(-k * (hi - m) ** 2) - np.exp(-k * (lo - m) ** 2)
        ) / (2 * k)

    mx, my = mass_1d(x0, x1, mu[0]), mass_1d(y0, y1, mu[1])
    return a * np.array([mx * my, first_1d(x0, x1, mu[0]) * my, mx * first_1d(y0, y1, mu[1])])


def _box(x0, y0, x1, y1):
    return np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]])


def test_plumes_are_the_density_of_the_field_bit_for_bit():
    # The exact baseline integrates the very field the sensors read.
    points = np.random.default_rng(2).uniform(0.0, 1.0, (1000, 2))
    np.testing.assert_array_equal(
        Plumes(PAPER_SOURCES, A, K)(points), density(points, PAPER_SOURCES, A, K)
    )


def test_quadrature_of_a_smooth_plume_matches_the_closed_form():
    field = Plumes(np.array([[0.35, 0.6]]), np.array([0.6]), np.array([10.0]))
    for box in [((0.0, 0.0), (1.0, 1.0)), ((0.1, 0.45), (0.7, 0.9)), ((0.5, 0.0), (0.55, 0.3))]:
        got = polygon_moments([_box(*box[0], *box[1])], field, threshold=0.0)[0]
        want = _gaussian_box_moments(box, (0.35, 0.6), 0.6, 10.0)
        np.testing.assert_allclose(got, want, rtol=1e-6)


def _grid_in(poly, n):
    """Midpoints of an n x n grid over a convex polygon's bounding box that lie inside it."""
    lo, hi = poly.min(axis=0), poly.max(axis=0)
    t = (np.arange(n) + 0.5) / n
    q = lo + np.stack(np.meshgrid(t, t), -1).reshape(-1, 2) * (hi - lo)
    edges = np.roll(poly, -1, axis=0) - poly
    inside = np.ones(len(q), dtype=bool)
    for p, e in zip(poly, edges, strict=True):  # counter-clockwise: inside is left of each edge
        inside &= e[0] * (q[:, 1] - p[1]) - e[1] * (q[:, 0] - p[0]) >= 0
    return q[inside], np.prod(hi - lo) / n**2


def _fine_grid_reference(poly, field, threshold, n=2000):
    """Midpoint rule on 4 million points: independent of the adaptive quadrature."""
    q, da = _grid_in(poly, n)
    phi = field(q)
    rho = np.where(phi >= threshold, phi, 0.0)
    return np.array([rho.sum(), rho @ q[:, 0], rho @ q[:, 1]]) * da


def test_quadrature_across_the_threshold_matches_a_fine_reference():
    # A Voronoi cell that the contour phi = 0.3 crosses: rho jumps by 0.3 along a curve.
    robots = np.array([[0.3, 0.35], [0.75, 0.3], [0.5, 0.8], [0.1, 0.9]])
    cell = bounded_voronoi(robots).cells[0]
    field = Plumes(PAPER_SOURCES, A, K)
    got = polygon_moments([cell], field, 0.3)[0]
    want = _fine_grid_reference(cell, field, 0.3)
    phi_on_cell = field(_grid_in(cell, 50)[0])
    assert phi_on_cell.min() < 0.3 < phi_on_cell.max()  # the contour does cross the cell
    np.testing.assert_allclose(got[0], want[0], rtol=2e-5)
    np.testing.assert_allclose(got[1:] / got[0], want[1:] / want[0], atol=2e-5)
    # and the threshold matters at this accuracy: without it the mass is far off
    smooth = polygon_moments([cell], field, 0.0)[0]
    assert abs(smooth[0] - want[0]) > 100 * abs(got[0] - want[0])


def test_finer_quadrature_converges_across_the_threshold():
    robots = np.array([[0.3, 0.35], [0.75, 0.3], [0.5, 0.8], [0.1, 0.9]])
    cells = bounded_voronoi(robots).cells
    field = Plumes(PAPER_SOURCES, A, K)
    reference = polygon_moments(cells, field, 0.3, Quadrature(0.1, 0.0005))
    errors = [
        np.abs(polygon_moments(cells, field, 0.3, Quadrature(0.2, h)) - reference).max()
        for h in (0.02, 0.005)
    ]
    assert errors[1] < errors[0] / 2


def test_cell_masses_add_up_to_the_arena_integral():
    robots = np.random.default_rng(1).uniform(0.05, 0.95, (12, 2))
    part = exact_partition(robots, PAPER_SOURCES, A, K, threshold=0.0)
    total = sum(_gaussian_box_moments(((0, 0), (1, 1)), mu, 0.6, 10.0) for mu in PAPER_SOURCES)
    np.testing.assert_allclose(part.masses.sum(), total[0], rtol=1e-6)
    weighted = (part.centroids * part.masses[:, None]).sum(axis=0)
    np.testing.assert_allclose(weighted, total[1:], rtol=1e-6)


def test_exact_cell_without_mass_keeps_robot_position():
    # One narrow plume in the far corner: robot 0's cell lies wholly below the threshold.
    robots = np.array([[0.1, 0.1], [0.8, 0.85], [0.9, 0.6], [0.5, 0.5]])
    part = exact_partition(robots, np.array([[0.9, 0.9]]), [0.6], [100.0], threshold=0.1)
    assert part.masses[0] == 0.0
    np.testing.assert_array_equal(part.centroids[0], robots[0])
    assert part.masses[1] > 0.0


@pytest.fixture(scope="module")
def exact_run(scenario_dir):
    scenario = load_scenario(
        scenario_dir / "paper-static-cvt.toml", ["policy.algorithm=cvt-exact"], seed=0
    )
    sim = Simulation(scenario)
    return sim, sim.run()


def test_cvt_exact_converges_to_exact_centroids(exact_run):
    sim, result = exact_run
    s = sim.scenario
    assert result.summary()["algorithm"] == "cvt-exact"
    final = exact_partition(
        result.positions_final,
        np.array(s.sources.positions),
        sim.amplitudes,
        sim.decays,
        s.field.threshold,
    )
    distance = np.linalg.norm(final.centroids - result.positions_final, axis=1)
    assert distance.mean() < 0.005  # the convergence criterion of the discrete run
    assert result.mean_centroid_distance[0] > 0.05  # it came from far away


def test_cvt_exact_and_cvt_converge_to_the_same_configuration(exact_run, paper_runs):
    sim, exact = exact_run
    cvt_sim, cvt = paper_runs["paper-static-cvt"]
    np.testing.assert_array_equal(sim.start, cvt_sim.start)
    gap = np.linalg.norm(exact.positions_final - cvt.positions_final, axis=1)
    assert gap.mean() < 0.01
    # H1 and H2 are measured on the sensors in both runs, so they compare directly.
    np.testing.assert_allclose(exact.h1[-1], cvt.h1[-1], rtol=0.01)
