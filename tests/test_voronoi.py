import numpy as np
import pytest

from masnet_mj.partition import nearest_robot_brute_force
from masnet_mj.placement import grid_sensors
from masnet_mj.voronoi import (
    PLAIN_DIAGRAM_ABOVE,
    VoronoiDiagram,
    bounded_voronoi,
)
from masnet_mj.voronoi_ridges import RidgeMemo, Ridges


def _area(poly):
    x, y = poly[:, 0], poly[:, 1]
    return 0.5 * (np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


def _inside(poly, point):
    # Convex, counter-clockwise: the point is left of every edge.
    edges = np.roll(poly, -1, axis=0) - poly
    rel = point - poly
    return np.all(edges[:, 0] * rel[:, 1] - edges[:, 1] * rel[:, 0] >= -1e-12)


def test_cells_tile_the_arena_and_contain_their_generators():
    pts = np.random.default_rng(4).uniform(0.05, 0.95, (12, 2))
    vor = bounded_voronoi(pts)
    areas = [_area(c) for c in vor.cells]
    assert min(areas) > 0  # counter-clockwise
    np.testing.assert_allclose(sum(areas), 1.0, atol=1e-12)
    for p, cell in zip(pts, vor.cells, strict=True):
        assert _inside(cell, p)
        assert np.all((cell >= 0) & (cell <= 1))


def test_cells_agree_with_nearest_robot_assignment():
    pts = np.random.default_rng(5).uniform(0.05, 0.95, (8, 2))
    vor = bounded_voronoi(pts)
    sensors = grid_sensors(60, 60)
    assign = nearest_robot_brute_force(sensors, pts)
    for j in range(0, len(sensors), 7):
        assert _inside(vor.cells[assign[j]], sensors[j])


def test_neighbours_share_a_boundary():
    # Four robots in a row: only consecutive cells touch.
    pts = np.array([[0.1, 0.5], [0.35, 0.5], [0.6, 0.5], [0.85, 0.5]])
    np.testing.assert_array_equal(bounded_voronoi(pts).neighbours, [[0, 1], [1, 2], [2, 3]])


def test_corner_contact_is_not_a_neighbour():
    # A 2x2 lattice: diagonal cells meet at a single point only.
    pts = np.array([[0.25, 0.25], [0.75, 0.25], [0.25, 0.75], [0.75, 0.75]])
    np.testing.assert_array_equal(bounded_voronoi(pts).neighbours, [[0, 1], [0, 2], [1, 3], [2, 3]])


def test_single_generator_owns_the_square():
    vor = bounded_voronoi(np.array([[0.3, 0.6]]))
    np.testing.assert_allclose(_area(vor.cells[0]), 1.0)
    assert len(vor.neighbours) == 0


# --------------------------------------------------------------------------------------------
# The fast neighbours are the reference's, degenerate configurations included.


def _layouts(n: int, rng: np.random.Generator) -> dict[str, np.ndarray]:
    side = int(np.ceil(np.sqrt(n)))
    indices = np.stack(np.meshgrid(np.arange(side), np.arange(side)), -1).reshape(-1, 2)[:n]
    lattice = (indices + 0.5) / side
    t = np.linspace(0.01, 0.99, n)
    angle = rng.uniform(0.0, 2 * np.pi, n)
    radius = 0.4 + rng.normal(0.0, 1e-12, n)
    walls = rng.uniform(0.0, 1.0, (n, 2))
    on_wall = rng.random((n, 2)) < 0.4
    walls[on_wall] = rng.choice([1e-6, 1.0 - 1e-6], on_wall.sum())
    corner = rng.choice([1e-6, 1.0 - 1e-6], (n, 2)) + rng.uniform(-1e-3, 1e-3, (n, 2))
    layouts = {
        "uniform": rng.uniform(0.001, 0.999, (n, 2)),
        "lattice": lattice,
        "lattice-jittered": lattice + rng.normal(0.0, 1e-10, lattice.shape),
        "collinear": np.column_stack([t, np.full(n, 0.5)]),
        "collinear-diagonal": np.column_stack([t, 0.75 - 0.5 * t]),
        "near-cocircular": 0.5 + radius[:, None] * np.column_stack([np.cos(angle), np.sin(angle)]),
        "near-walls": walls,
        "near-corners": np.clip(corner, 1e-7, 1.0 - 1e-7),
    }
    return {name: np.unique(p, axis=0) for name, p in layouts.items()}


@pytest.mark.parametrize("n", [12, 100, 1000])
def test_fast_neighbours_equal_the_reference(n: int) -> None:
    rng = np.random.default_rng(n)
    for name, points in _layouts(n, rng).items():
        expected = bounded_voronoi(points).neighbours
        actual = VoronoiDiagram(points).neighbours
        assert actual.dtype == expected.dtype, name
        np.testing.assert_array_equal(actual, expected, err_msg=name)


def test_fast_neighbours_follow_the_arena_size() -> None:
    points = np.random.default_rng(7).uniform(0.1, 2.9, (40, 2))
    np.testing.assert_array_equal(
        VoronoiDiagram(points, 3.0).neighbours, bounded_voronoi(points, 3.0).neighbours
    )


def test_fast_neighbours_of_one_generator_are_none() -> None:
    assert VoronoiDiagram(np.array([[0.3, 0.6]])).neighbours.shape == (0, 2)


def _cells_one_by_one(points: np.ndarray, size: float = 1.0) -> list[np.ndarray]:
    """The cells as the first version built them: a loop in Python over the regions."""
    from masnet_mj.voronoi import Voronoi, _mirrored

    vor = Voronoi(_mirrored(points, size))
    cells = []
    for i in range(len(points)):
        poly = vor.vertices[vor.regions[vor.point_region[i]]]
        centre = poly.mean(axis=0)
        order = np.argsort(np.arctan2(poly[:, 1] - centre[1], poly[:, 0] - centre[0]))
        cells.append(np.clip(poly[order], 0.0, size))
    return cells


@pytest.mark.parametrize("n", [2, 12, 1000])
def test_cells_sorted_at_once_equal_the_cells_sorted_one_by_one(n: int) -> None:
    rng = np.random.default_rng(n)
    for name, points in _layouts(n, rng).items():
        expected = _cells_one_by_one(points)
        actual = bounded_voronoi(points).cells
        assert len(actual) == len(expected), name
        for a, e in zip(actual, expected, strict=True):
            np.testing.assert_array_equal(a, e, err_msg=name)


# One diagram read both ways is the reference read once each way.


@pytest.mark.parametrize(("n", "size"), [(1, 1.0), (12, 1.0), (50, 1.0), (40, 3.0), (100, 1.0)])
def test_one_diagram_gives_the_reference_cells_and_neighbours_bit_for_bit(
    n: int, size: float
) -> None:
    # Up to PLAIN_DIAGRAM_ABOVE generators, and above it where the plain diagram is unsound,
    # the cells are the mirror's to the bit; above it they are cut from the square (within
    # rounding, see test_cells_cut_from_the_square_are_the_mirrors).
    rng = np.random.default_rng(n)
    for name, points in _layouts(n, rng).items():
        points = points * size
        reference = bounded_voronoi(points, size)
        diagram = VoronoiDiagram(points, size)
        np.testing.assert_array_equal(diagram.neighbours, reference.neighbours, err_msg=name)
        assert len(diagram.cells) == len(reference.cells), name
        for a, e in zip(diagram.cells, reference.cells, strict=True):
            if n <= PLAIN_DIAGRAM_ABOVE or diagram._full is not None:
                np.testing.assert_array_equal(a, e, err_msg=name)
            else:  # generators 1e-6 m from a wall: the mirror's bisector of a point and its
                # image 2e-6 m apart is off by ~1e-12 m where the wall itself is exact
                _assert_same_polygon(a, e, 1e-11 * size)


def _assert_same_polygon(got: np.ndarray, expected: np.ndarray, tolerance: float) -> None:
    """The same convex polygon: vertex sets within ``tolerance`` of each other either way,
    the same area, counter-clockwise."""
    distance = np.abs(got[:, None, :] - expected[None, :, :]).max(axis=2)
    assert distance.min(axis=1).max() <= tolerance and distance.min(axis=0).max() <= tolerance
    assert _area(got) > 0.0
    np.testing.assert_allclose(_area(got), _area(expected), rtol=0.0, atol=tolerance)


def _clustered_layout(n: int, size: float, seed: int) -> np.ndarray:
    """n generators in (0, size)^2, a quarter clustered against one wall and one corner (cells
    that reach far); with an odd seed all packed in a corner. Shape (n, 2) [m]."""
    points = np.random.default_rng(seed).uniform(0.0, size, (n, 2))
    points[: n // 4] *= 0.2
    if seed % 2:
        points *= 0.2
    return points


@pytest.mark.parametrize(("n", "size"), [(60, 1.0), (300, 5.0), (1000, 9.0)])
def test_cells_cut_from_the_square_are_the_mirrors(n: int, size: float) -> None:
    cut = 0
    for seed in range(4):
        # Cells of the packed layouts reach across most of the square (unbounded in the
        # plain diagram).
        points = _clustered_layout(n, size, seed)
        diagram = VoronoiDiagram(points, size)
        cells = diagram.cells
        cut += diagram._full is None  # the mirror was never built
        for a, e in zip(cells, bounded_voronoi(points, size).cells, strict=True):
            _assert_same_polygon(a, e, 1e-12 * size)
        assert sum(_area(c) for c in cells) == pytest.approx(size**2, rel=1e-12)
    assert cut >= 3


def test_lazy_cells_are_built_on_first_read_only() -> None:
    points = np.random.default_rng(3).uniform(0.05, 0.95, (12, 2))
    diagram = VoronoiDiagram(points)
    cells = diagram.lazy_cells()
    assert len(cells) == 12 and "cells" not in vars(diagram)
    first = cells[0]
    assert "cells" in vars(diagram)
    assert first is diagram.cells[0]
    assert all(a is b for a, b in zip(cells, diagram.cells, strict=True))


def test_cells_of_a_consensus_run_are_the_reference_cells_at_every_tick() -> None:
    # The consensus policy hands its diagram's cells on (LazyCells): what observers read as
    # TickState.cells must be bounded_voronoi's of the tick's positions, to the bit.
    from pathlib import Path

    from masnet_mj.scenario import load_scenario
    from masnet_mj.simulation import Simulation
    from masnet_mj.tick import TickState
    from masnet_mj.voronoi import LazyCells

    path = Path(__file__).resolve().parent.parent / "scenarios" / "paper-dynamic-consensus.toml"
    scenario = load_scenario(path, ["sensors.grid=[30, 30]"], duration=1.0)
    states: list[TickState] = []
    Simulation(scenario).run(observers=[states.append])
    assert len(states) == 51 and isinstance(states[0].policy_cells, LazyCells)
    for state in states:
        reference = bounded_voronoi(state.positions, state.arena_size).cells
        assert state.cells is not None and len(state.cells) == len(reference)
        for a, e in zip(state.cells, reference, strict=True):
            np.testing.assert_array_equal(a, e)


# Above PLAIN_DIAGRAM_ABOVE generators the neighbours come from the generators' own diagram,
# its ridges clipped to the square; they are the full mirror's.


@pytest.mark.parametrize(("n", "size"), [(60, 1.0), (300, 5.0), (1000, 9.0)])
def test_clipped_neighbours_equal_the_reference_on_random_layouts(n: int, size: float):
    used = 0
    for seed in range(8):
        points = _clustered_layout(n, size, seed)  # packed ones: most ridges leave the square
        diagram = VoronoiDiagram(points, size)
        used += diagram._full is None
        np.testing.assert_array_equal(diagram.neighbours, bounded_voronoi(points, size).neighbours)
    assert used >= 6  # the plain diagram served most layouts (it falls back when degenerate)


def test_clipped_lengths_of_segments_in_and_across_the_square() -> None:
    from masnet_mj.voronoi import _clipped_lengths

    ends = np.array(
        [
            [[0.2, 0.2], [0.6, 0.5]],  # inside: 0.5
            [[-1.0, 0.5], [3.0, 0.5]],  # across, along a row: 2
            [[-1.0, -1.0], [3.0, 3.0]],  # through two corners: 2 sqrt 2
            [[2.5, 0.0], [2.5, 2.0]],  # beyond a wall, parallel to it
            [[-1.0, 1.0], [1.0, 3.0]],  # touches the corner (0, 2) only
            [[1.0, 1.0], [1.0, 1.0]],  # a point
        ]
    )
    np.testing.assert_allclose(
        _clipped_lengths(ends, 2.0), [0.5, 2.0, 2 * np.sqrt(2), 0.0, 0.0, 0.0], atol=1e-15
    )


def test_plain_diagram_falls_back_when_degenerate_and_builds_the_mirror_only_for_cells() -> None:
    lattice = _layouts(100, np.random.default_rng(100))["lattice"]
    diagram = VoronoiDiagram(lattice)
    assert diagram._full is not None  # co-circular: the full mirror
    np.testing.assert_array_equal(diagram.neighbours, bounded_voronoi(lattice).neighbours)
    points = np.random.default_rng(5).uniform(0.0, 3.0, (100, 2))
    diagram = VoronoiDiagram(points, 3.0)
    assert diagram._full is None and len(diagram.neighbours) > 0
    for a, e in zip(diagram.cells, bounded_voronoi(points, 3.0).cells, strict=True):
        _assert_same_polygon(a, e, 3e-12)
    assert diagram._full is None  # the cells were cut from the square, not the mirror's


class _CountingMemo(RidgeMemo):
    """A memo that records every ridge set it hands out."""

    def __init__(self) -> None:
        super().__init__()
        self.handed: list[Ridges] = []

    def ridges(self, points: np.ndarray, radius: float) -> Ridges:
        got = super().ridges(points, radius)
        self.handed.append(got)
        return got


@pytest.mark.parametrize(("n", "size"), [(PLAIN_DIAGRAM_ABOVE + 1, 1.0), (300, 5.0)])
def test_a_diagram_through_a_memo_is_the_diagram_without_one(n: int, size: float) -> None:
    points = _clustered_layout(n, size, 0)
    memo = _CountingMemo()
    kept = memo.ridges(points, 3.0 * size)  # the tracker's, for a larger disk, first
    diagram = VoronoiDiagram(points, size, memo=memo)
    plain = VoronoiDiagram(points, size)
    assert diagram._full is None and plain._full is None  # both read the plain diagram
    np.testing.assert_array_equal(diagram.neighbours, plain.neighbours)
    for a, e in zip(diagram.cells, plain.cells, strict=True):
        np.testing.assert_array_equal(a, e)
    # The neighbours and the cells both read the tracker's ridges: no second qhull diagram.
    assert len(memo.handed) == 3 and all(r is kept for r in memo.handed)
