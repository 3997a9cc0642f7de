"""The square cut by half-planes, many polygons at once: areas, vertices, orientation."""

import numpy as np

from masnet_mj.halfplanes import clip_square


def _area(polygon: np.ndarray) -> float:
    x, y = polygon[:, 0], polygon[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


def test_each_polygon_is_cut_by_its_own_half_planes_only() -> None:
    # Polygon 0: x <= 0.5 (a rectangle); 1: x + y <= 1, through two corners (a triangle, no
    # duplicate vertex); 2: no half-plane (the square); 3: x <= 0.25 and y >= 0.5.
    owner = np.array([3, 0, 1, 3])
    normal = np.array([[1.0, 0.0], [2.0, 0.0], [1.0, 1.0], [0.0, -1.0]])
    offset = np.array([0.25, 1.0, 1.0, -0.5])
    cells = clip_square(1.0, 4, owner, normal, offset)
    assert [len(c) for c in cells] == [4, 3, 4, 4]
    np.testing.assert_allclose([_area(c) for c in cells], [0.5, 0.5, 1.0, 0.125], atol=1e-15)
    np.testing.assert_allclose(sorted(map(tuple, cells[1])), [(0, 0), (0, 1), (1, 0)], atol=0)
    np.testing.assert_allclose(cells[3].min(axis=0), [0.0, 0.5])
    np.testing.assert_allclose(cells[3].max(axis=0), [0.25, 1.0])


def test_half_planes_that_leave_nothing_give_an_empty_polygon() -> None:
    cells = clip_square(2.0, 2, np.array([0, 0]), np.array([[1.0, 0.0], [-1.0, 0.0]]),
                        np.array([0.5, -1.0]))  # fmt: skip
    assert cells[0].shape == (0, 2)
    np.testing.assert_array_equal(cells[1], [[0, 0], [2, 0], [2, 2], [0, 2]])


def test_random_cuts_are_convex_counter_clockwise_and_inside_every_half_plane() -> None:
    rng = np.random.default_rng(4)
    count, planes = 50, 400
    owner = rng.integers(0, count, planes)
    centre = rng.uniform(0.3, 0.7, (count, 2))  # each polygon keeps its centre
    normal = rng.normal(size=(planes, 2))
    offset = np.einsum("ij,ij->i", normal, centre[owner]) + rng.uniform(0.0, 0.3, planes)
    cells = clip_square(1.0, count, owner, normal, offset)
    for k, cell in enumerate(cells):
        assert _area(cell) > 0.0
        edges = np.roll(cell, -1, axis=0) - cell
        turn = edges[:, 0] * np.roll(edges, -1, axis=0)[:, 1]
        turn -= edges[:, 1] * np.roll(edges, -1, axis=0)[:, 0]
        assert (turn > -1e-15).all()  # convex, counter-clockwise
        mine = owner == k
        assert (cell @ normal[mine].T <= offset[mine] + 1e-12).all()
        assert (cell >= -1e-15).all() and (cell <= 1.0 + 1e-15).all()
        # Every half-plane's corner of the square that it keeps lies in the polygon's hull:
        # brute force on a fine grid, the polygon's area is the kept area.
        grid = (np.stack(np.meshgrid(*[np.arange(200) + 0.5] * 2), -1).reshape(-1, 2)) / 200
        kept = (grid @ normal[mine].T <= offset[mine]).all(axis=1).mean()
        assert abs(kept - _area(cell)) < 0.01
