"""The power diagram's ridges, and the power cells of a sensor grid read off them."""

from pathlib import Path

import numpy as np
import pytest

from masnet_mj.layout import sensor_positions
from masnet_mj.partition import equitable
from masnet_mj.partition import power as power_module
from masnet_mj.partition.power import (
    _raster_assignment,
    power_assignment,
    power_assignment_brute_force,
)
from masnet_mj.partition.power_ridges import PowerCells, power_ridges
from masnet_mj.partition.raster import SensorGrid
from masnet_mj.scenario import load_scenario
from masnet_mj.voronoi import VoronoiDiagram
from masnet_mj.voronoi_ridges import ridges

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"


def _grid(nx: int, size: float) -> tuple[np.ndarray, SensorGrid]:
    xs = (np.arange(nx) + 0.5) * size / nx
    x, y = np.meshgrid(xs, xs)
    sensors = np.column_stack([x.ravel(), y.ravel()])
    grid = SensorGrid.of(sensors)
    assert grid is not None
    return sensors, grid


def _lattice(n: int, size: float) -> np.ndarray:
    k = int(np.ceil(np.sqrt(n)))
    xs = (np.arange(k) + 0.5) * size / k
    x, y = np.meshgrid(xs, xs)
    return np.column_stack([x.ravel(), y.ravel()])[:n]


def _segments(diagram) -> dict[tuple[int, int], np.ndarray]:
    """Each ridge's ends, keyed by its generators (lower first), in lexicographic order."""
    out = {}
    for pair, ends in zip(diagram.pairs.tolist(), diagram.ends, strict=True):
        out[tuple(sorted(pair))] = ends[np.lexsort((ends[:, 1], ends[:, 0]))]
    return out


def test_equal_weights_give_the_voronoi_ridges():
    rng = np.random.default_rng(0)
    points = rng.uniform(0, 3, (200, 2))
    power = _segments(power_ridges(points, np.full(200, 0.7), 10.0))
    plain = _segments(ridges(points, 10.0))
    assert power.keys() == plain.keys()
    for key, ends in power.items():  # rays too: cut as far from the same vertex
        np.testing.assert_allclose(ends, plain[key], atol=1e-9)


def test_ridges_are_equal_power_lines_perpendicular_to_their_generators():
    rng = np.random.default_rng(1)
    points, weights = rng.uniform(0, 3, (150, 2)), rng.normal(0, 0.05, 150)
    diagram = power_ridges(points, weights, 10.0)
    a, b = diagram.pairs.T
    for end in range(2):
        q = diagram.ends[:, end]
        power_a = ((q - points[a]) ** 2).sum(axis=1) - weights[a]
        power_b = ((q - points[b]) ** 2).sum(axis=1) - weights[b]
        np.testing.assert_allclose(power_a, power_b, atol=1e-9)
    along = diagram.ends[:, 1] - diagram.ends[:, 0]
    cosine = np.einsum("ij,ij->i", along, points[b] - points[a]) / (
        np.hypot(*along.T) * np.hypot(*(points[b] - points[a]).T)
    )
    np.testing.assert_allclose(cosine, 0.0, atol=1e-9)


def test_hidden_generators_have_no_ridge():
    rng = np.random.default_rng(2)
    points = rng.uniform(0.2, 0.8, (60, 2))
    weights = np.zeros(60)
    weights[:6] = -1.0  # far below their neighbours': empty cells
    diagram = power_ridges(points, weights, 5.0)
    sensors, _ = _grid(200, 1.0)
    assignment, _ = power_assignment_brute_force(sensors, points, weights)
    has_cell = np.bincount(assignment, minlength=60) > 0
    has_ridge = np.bincount(diagram.pairs.ravel(), minlength=60) > 0
    assert not has_cell[:6].any()
    assert not has_ridge[:6].any()
    assert has_ridge[6:].all()


def test_a_generator_coplanar_with_a_lower_facet_makes_the_diagram_unsound():
    # Lifted, the triangle spans the plane z = x + y; (0.25, 0.25) with w = -0.375 lies on it
    # (its cell is empty in exact arithmetic, a sliver after rounding), and (0.3, 0.3) far
    # above it closes the hull.
    points = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [0.25, 0.25], [0.3, 0.3]])
    weights = np.array([0.0, 0.0, 0.0, -0.375, -5.0])
    assert not power_ridges(points, weights, 5.0).sound
    weights[3] = 0.0  # below the plane: a vertex of the lower hull, a cell of its own
    assert power_ridges(points, weights, 5.0).sound


@pytest.mark.parametrize("layout", ["uniform", "packed", "jittered-lattice", "hidden"])
@pytest.mark.parametrize("size", [1.0, 9.0])
def test_grid_power_cells_equal_the_brute_force_to_the_bit(layout, size):
    rng = np.random.default_rng([sum(map(ord, layout)), int(size)])
    sensors, grid = _grid(180, size)
    n = 120
    robots = {
        "uniform": lambda: rng.uniform(0, size, (n, 2)),
        "packed": lambda: rng.uniform(0, 0.15 * size, (n, 2)),
        "jittered-lattice": lambda: _lattice(n, size) + rng.normal(0, 1e-4 * size, (n, 2)),
        "hidden": lambda: rng.uniform(0, size, (n, 2)),
    }[layout]()
    weights = rng.normal(0, 0.02, n) * size**2
    if layout == "hidden":
        weights[:10] -= 2.0 * size**2
    rastered = _raster_assignment(grid, robots, weights)
    assert rastered is not None  # the raster path is taken, and it reads most sensors' cells
    assert rastered[1] < 0.05 * len(sensors)  # off the ridges, not by the brute force
    fast, fast_cost = power_assignment(sensors, robots, weights, grid)
    slow, slow_cost = power_assignment_brute_force(sensors, robots, weights)
    np.testing.assert_array_equal(fast, slow)
    np.testing.assert_array_equal(fast_cost, slow_cost)
    if layout == "hidden":
        assert not np.isin(np.arange(10), fast).any()


def _degenerate(case: str, rng: np.random.Generator) -> np.ndarray:
    """Robots whose (equal-weight) diagram the raster must not read."""
    if case == "lattice":  # four co-circular generators at every vertex
        return _lattice(64, 1.0)
    if case == "co-circular":  # every lifted point on one plane
        angle = np.linspace(0, 2 * np.pi, 40, endpoint=False)
        return 0.5 + 0.3 * np.column_stack([np.cos(angle), np.sin(angle)])
    points = rng.uniform(0, 1, (40, 2))
    if case == "coincident":
        return np.vstack([points, points[:30]])
    if case == "near-coincident":
        return np.vstack([points, points[:10] + 1e-13])
    return np.column_stack([np.linspace(0.1, 0.9, 50), np.full(50, 0.5)])  # collinear


@pytest.mark.parametrize(
    "case", ["lattice", "co-circular", "coincident", "near-coincident", "collinear"]
)
def test_degenerate_diagrams_fall_back_and_stay_exact(case):
    rng = np.random.default_rng(7)
    sensors, grid = _grid(120, 1.0)
    robots = _degenerate(case, rng)
    weights = np.zeros(len(robots))
    assert _raster_assignment(grid, robots, weights) is None
    fast, _ = power_assignment(sensors, robots, weights, grid)
    slow, _ = power_assignment_brute_force(sensors, robots, weights)
    np.testing.assert_array_equal(fast, slow)


def test_the_grid_ascent_equals_the_brute_force_ascent(monkeypatch):
    rng = np.random.default_rng(3)
    sensors, grid = _grid(120, 3.0)
    robots = rng.uniform(0, 1.0, (80, 2))
    readings = np.exp(-((sensors - [2.0, 2.0]) ** 2).sum(axis=1) / 0.5)
    area = 9.0 / len(sensors)
    on_grid = equitable.equalize_weights(
        sensors, readings, robots, area, np.zeros(80), 1.0, 25, 1e-6, grid
    )
    monkeypatch.setattr(power_module, "BRUTE_FORCE_MAX_ROBOTS", 10**6)
    brute = equitable.equalize_weights(sensors, readings, robots, area, np.zeros(80), 1.0, 25, 1e-6)
    assert on_grid.evaluations == brute.evaluations == 25
    np.testing.assert_array_equal(on_grid.weights, brute.weights)
    np.testing.assert_array_equal(on_grid.partition.assignment, brute.partition.assignment)
    # and the ascent did move the workloads towards equal
    spread = np.ptp(on_grid.partition.masses) / on_grid.partition.masses.mean()
    start = power_assignment_brute_force(sensors, robots, np.zeros(80))[0]
    masses = np.bincount(start, weights=readings * area, minlength=80)
    assert spread < 0.5 * np.ptp(masses) / masses.mean()


@pytest.mark.parametrize("shape", ["[40,250]", "[250,40]", "[7,300]"])
def test_a_scenarios_rectangular_grid_gives_the_brute_force_cells(shape):
    scenario = load_scenario(SCENARIOS / "swarm-100.toml", [f"sensors.grid={shape}"])
    sensors = sensor_positions(scenario)
    grid = SensorGrid.of(sensors)
    assert grid is not None
    rng = np.random.default_rng(1)
    robots = rng.uniform(0, scenario.arena_size, (100, 2))
    weights = rng.normal(0, 0.05, 100)
    assert _raster_assignment(grid, robots, weights) is not None
    fast, _ = power_assignment(sensors, robots, weights, grid)
    np.testing.assert_array_equal(fast, power_assignment_brute_force(sensors, robots, weights)[0])


def _inside(polygon: np.ndarray, points: np.ndarray, slack: float) -> np.ndarray:
    """Whether each point lies in the counter-clockwise convex polygon, within ``slack`` [m]."""
    edge = np.roll(polygon, -1, axis=0) - polygon
    rel = points[:, None, :] - polygon[None, :, :]
    cross = edge[None, :, 0] * rel[:, :, 1] - edge[None, :, 1] * rel[:, :, 0]
    return np.all(cross >= -slack * np.hypot(*edge.T)[None, :], axis=1)


def _area(polygon: np.ndarray) -> float:
    x, y = polygon.T
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


@pytest.mark.parametrize("n", [2, 40, 150])
def test_power_cell_polygons_tile_the_arena_and_hold_their_sensors(n):
    rng = np.random.default_rng(n)
    size = 3.0
    robots = rng.uniform(0, size, (n, 2))
    weights = rng.normal(0, 0.05, n) * size**2
    weights[: n // 10] -= 2.0 * size**2  # empty cells
    cells = PowerCells(robots, weights, size).cells
    assert len(cells) == n
    sensors, _ = _grid(90, size)
    assignment, _ = power_assignment_brute_force(sensors, robots, weights)
    for i, cell in enumerate(cells):
        mine = sensors[assignment == i]
        if not len(cell):
            assert not len(mine)  # an empty polygon serves no sensor
            continue
        assert _inside(cell, mine, 1e-9).all()
        # ... and no other robot's sensor lies strictly inside it
        others = sensors[assignment != i]
        assert not _inside(cell, others, -1e-9).any()
    assert sum(_area(c) for c in cells if len(c)) == pytest.approx(size**2, rel=1e-12)
    if n > 10:
        assert sum(not len(c) for c in cells) >= 1


def test_power_cells_with_equal_weights_are_the_voronoi_cells():
    rng = np.random.default_rng(5)
    points = rng.uniform(0, 1, (80, 2))
    power = PowerCells(points, np.full(80, 0.3), 1.0).cells
    plain = VoronoiDiagram(points, 1.0).cells
    for a, b in zip(power, plain, strict=True):
        assert len(a) == len(b)
        np.testing.assert_allclose(np.sort(a, axis=0), np.sort(b, axis=0), atol=1e-12)
    # collinear robots have no power diagram: every pair cuts, and the cells still tile
    line = np.column_stack([np.linspace(0.1, 0.9, 7), np.full(7, 0.5)])
    strips = PowerCells(line, np.zeros(7), 1.0).cells
    assert sum(_area(c) for c in strips) == pytest.approx(1.0, rel=1e-12)
