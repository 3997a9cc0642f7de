"""Exact Voronoi cells of the robots clipped to the square arena, and their neighbour pairs.

Uses the mirror construction: reflecting the generators across the four walls makes the
Voronoi cells of the original generators exactly their cells clipped to the square, with no
polygon clipping. Plain numpy and scipy.

:func:`voronoi_neighbours` gives the neighbour pairs alone, with array operations on qhull's
diagram (about n log n, qhull's cost); :func:`bounded_voronoi` is the reference, which also
builds every cell (all sorted at once, no loop in Python per cell). Both keep a pair iff its
Voronoi ridge is longer than ``_MIN_RIDGE``; tests check they agree on random and
near-degenerate configurations (tests/test_voronoi.py).

:class:`VoronoiDiagram` is one qhull diagram read both ways: its neighbour pairs are
:func:`voronoi_neighbours`'s and its cells, built on first access, :func:`bounded_voronoi`'s, to
the bit. The consensus policy needs the pairs every tick and a recording the cells on some
ticks: one diagram per tick serves both.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from functools import cached_property
from typing import NamedTuple, overload

import numpy as np
from scipy.spatial import QhullError, Voronoi

# Ridges shorter than this [m] are a shared corner, not a shared boundary (four co-circular
# generators), and do not make two cells neighbours.
_MIN_RIDGE = 1e-9


class BoundedVoronoi(NamedTuple):
    """Voronoi cells inside the arena.

    Attributes:
        cells: One convex polygon per generator, counter-clockwise. Each shape (k, 2) [m].
        neighbours: Index pairs (i < j) of cells that share a boundary segment. Shape (p, 2) int.
    """

    cells: list[np.ndarray]
    neighbours: np.ndarray


def bounded_voronoi(points: np.ndarray, size: float = 1.0) -> BoundedVoronoi:
    """Voronoi cells of ``points`` clipped to the square (0, size)^2.

    Args:
        points: Generators, strictly inside the square and pairwise distinct. Shape (n, 2) [m].
        size: Side of the square [m].

    Returns:
        The clipped cells and the neighbour pairs.
    """
    points = np.asarray(points, dtype=float)
    n = len(points)
    if n == 1:
        return BoundedVoronoi(cells=[_square(size)], neighbours=np.zeros((0, 2), dtype=np.intp))
    mirrored = _mirrored(points, size)
    try:
        vor = Voronoi(mirrored)
    except QhullError as exc:
        raise ValueError(f"Voronoi diagram failed (coincident generators?): {exc}") from None
    cells = _cells(vor, n, size)
    ridges = vor.ridge_points
    inside = np.flatnonzero((ridges[:, 0] < n) & (ridges[:, 1] < n))
    # Ridges between two original generators are bounded: both vertex ids are valid.
    ends = np.array([vor.ridge_vertices[k] for k in inside], dtype=np.intp).reshape(-1, 2)
    length = np.linalg.norm(vor.vertices[ends[:, 0]] - vor.vertices[ends[:, 1]], axis=1)
    pairs = np.sort(ridges[inside][length > _MIN_RIDGE], axis=1)
    order = np.lexsort((pairs[:, 1], pairs[:, 0]))
    return BoundedVoronoi(cells=cells, neighbours=pairs[order].astype(np.intp))


def voronoi_neighbours(points: np.ndarray, size: float = 1.0) -> np.ndarray:
    """Index pairs of the cells of ``points`` clipped to (0, size)^2 that share a boundary
    segment: :func:`bounded_voronoi`'s ``neighbours``, without building the cells.

    The same qhull diagram of the same mirrored points, read with array operations only, so the
    ridge lengths are the reference's to the last bit, degenerate inputs included. (A Delaunay
    triangulation with circumcentres computed here is about 1.5 times faster, but disagrees on
    near-co-circular generators: qhull merges such triangles into one Voronoi vertex, a ridge
    of length 0, where exact circumcentres are up to 1e-7 m apart; measured in docs/swarm.md.)

    Args:
        points: Generators, strictly inside the square and pairwise distinct. Shape (n, 2) [m].
        size: Side of the square [m].

    Returns:
        Pairs (i < j), sorted. Shape (p, 2) int.
    """
    return VoronoiDiagram(points, size).neighbours


class VoronoiDiagram:
    """qhull's diagram of the generators mirrored across the walls, built once, read twice.

    Args:
        points: Generators, strictly inside the square and pairwise distinct. Shape (n, 2) [m].
        size: Side of the square [m].

    Raises:
        ValueError: If qhull fails (coincident generators).
    """

    def __init__(self, points: np.ndarray, size: float = 1.0) -> None:
        points = np.asarray(points, dtype=float)
        self.n, self.size = len(points), size
        self._vor: Voronoi | None = None
        if self.n < 2:  # one cell is the whole square; no diagram to build
            return
        try:
            self._vor = Voronoi(_mirrored(points, size))
        except QhullError as exc:
            raise ValueError(f"Voronoi diagram failed (coincident generators?): {exc}") from None

    @cached_property
    def neighbours(self) -> np.ndarray:
        """Pairs (i < j) of cells that share a boundary segment, sorted. Shape (p, 2) int."""
        vor, n = self._vor, self.n
        if vor is None:
            return np.zeros((0, 2), dtype=np.intp)
        ridges = vor.ridge_points
        inside = (ridges[:, 0] < n) & (ridges[:, 1] < n)
        # In 2-D every ridge has two vertex ids (-1 for a vertex at infinity); ridges between
        # two original generators are bounded, since the mirror images surround them.
        ends = np.asarray(vor.ridge_vertices, dtype=np.intp).reshape(-1, 2)[inside]
        length = np.linalg.norm(vor.vertices[ends[:, 0]] - vor.vertices[ends[:, 1]], axis=1)
        pairs = np.sort(ridges[inside][length > _MIN_RIDGE], axis=1)
        order = np.lexsort((pairs[:, 1], pairs[:, 0]))
        return pairs[order].astype(np.intp)

    @cached_property
    def cells(self) -> list[np.ndarray]:
        """The cells clipped to the square, counter-clockwise; :func:`bounded_voronoi`'s."""
        if self._vor is None:
            return [_square(self.size)] if self.n else []
        return _cells(self._vor, self.n, self.size)

    def lazy_cells(self) -> LazyCells:
        """The cells as a sequence that builds them on first access (see :class:`LazyCells`)."""
        return LazyCells(self)


class LazyCells(Sequence[np.ndarray]):
    """A diagram's cells, built when first read: a policy that needs only the neighbours hands
    these on, and an observer that draws the cells pays for them only on the ticks it draws."""

    def __init__(self, diagram: VoronoiDiagram) -> None:
        self._diagram = diagram

    def __len__(self) -> int:
        return self._diagram.n

    @overload
    def __getitem__(self, index: int) -> np.ndarray: ...

    @overload
    def __getitem__(self, index: slice) -> list[np.ndarray]: ...

    def __getitem__(self, index: int | slice) -> np.ndarray | list[np.ndarray]:
        return self._diagram.cells[index]

    def __iter__(self) -> Iterator[np.ndarray]:
        return iter(self._diagram.cells)


def _square(size: float) -> np.ndarray:
    """The arena as a counter-clockwise polygon. Shape (4, 2) [m]."""
    return np.array([[0.0, 0.0], [size, 0.0], [size, size], [0.0, size]])


def _cells(vor: Voronoi, n: int, size: float) -> list[np.ndarray]:
    """The regions of the first ``n`` generators as counter-clockwise polygons in the square.

    Each region's vertices sorted by angle about their mean, all regions at once: one sort
    of (region, angle) keys rather than a loop in Python per cell. The regions of original
    generators are bounded (the mirror images surround them), so no vertex id is -1.
    """
    regions = [vor.regions[k] for k in vor.point_region[:n]]
    counts = np.fromiter((len(r) for r in regions), dtype=np.intp, count=n)
    ids = np.fromiter((v for r in regions for v in r), dtype=np.intp, count=int(counts.sum()))
    vertices = vor.vertices[ids]
    starts = np.concatenate([[0], np.cumsum(counts)[:-1]])
    # Summed row after row in each region, as poly.mean(axis=0) sums: the same centres.
    centres = np.add.reduceat(vertices, starts, axis=0) / counts[:, None]
    offset = vertices - np.repeat(centres, counts, axis=0)
    angle = np.arctan2(offset[:, 1], offset[:, 0])
    order = np.lexsort((angle, np.repeat(np.arange(n), counts)))
    return np.split(np.clip(vertices[order], 0.0, size), starts[1:])


def _mirrored(points: np.ndarray, size: float) -> np.ndarray:
    """The points, then their reflections across x = 0, x = size, y = 0, y = size. Shape (5n, 2)."""
    x, y = points[:, 0], points[:, 1]
    return np.concatenate(
        [
            points,
            np.column_stack([-x, y]),
            np.column_stack([2 * size - x, y]),
            np.column_stack([x, -y]),
            np.column_stack([x, 2 * size - y]),
        ]
    )
