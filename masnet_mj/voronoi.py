"""Exact Voronoi cells of the robots clipped to the square arena, and their neighbour pairs.

Uses the mirror construction: reflecting the generators across the four walls makes the
Voronoi cells of the original generators exactly their cells clipped to the square, with no
polygon clipping. Plain numpy and scipy.

:func:`bounded_voronoi` is the reference, which builds every cell (all sorted at once, no loop
in Python per cell) and the neighbour pairs. :class:`VoronoiDiagram` is one qhull diagram read
both ways: its neighbour pairs come from array operations on qhull's diagram alone (about
n log n, qhull's cost) and its cells, built on first access, are :func:`bounded_voronoi`'s, to
the bit. Both keep a pair iff its Voronoi ridge is longer than ``_MIN_RIDGE``; tests check they
agree on random and near-degenerate configurations (tests/test_voronoi.py).

The consensus policy needs the pairs every tick and a recording the cells on some ticks: one
diagram per tick serves both. Above ``PLAIN_DIAGRAM_ABOVE`` generators the pairs come from the
generators' own diagram with its ridges clipped to the square (n points instead of 5n:
:func:`~masnet_mj.voronoi_ridges.ridges`, the diagram the partition tracker reads the same tick,
shared with it through the run's :class:`~masnet_mj.voronoi_ridges.RidgeMemo` when one is
given), equal to the full mirror's in exact arithmetic; near-degenerate diagrams, where qhull's
rounding depends on the point set, fall back to the full mirror; so do the cells, which above it
are the square cut by each generator's neighbours' half-planes (:mod:`~masnet_mj.halfplanes`),
equal to the mirror's within rounding.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from functools import cached_property
from typing import TYPE_CHECKING, NamedTuple, overload

import numpy as np
from scipy.spatial import Voronoi

from masnet_mj.accelerators import PLAIN_DIAGRAM_ABOVE
from masnet_mj.halfplanes import clip_square
from masnet_mj.voronoi_ridges import DEGENERATE_RIDGE, RidgeMemo, Ridges, qhull_voronoi, ridges

if TYPE_CHECKING:  # an annotation only: reading cells needs no partition package loaded
    from masnet_mj.partition.power_ridges import PowerCells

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
    vor = qhull_voronoi(_mirrored(points, size))
    cells = _cells(vor, n, size)
    ridges = vor.ridge_points
    inside = np.flatnonzero((ridges[:, 0] < n) & (ridges[:, 1] < n))
    # Ridges between two original generators are bounded: both vertex ids are valid.
    ends = np.array([vor.ridge_vertices[k] for k in inside], dtype=np.intp).reshape(-1, 2)
    length = np.linalg.norm(vor.vertices[ends[:, 0]] - vor.vertices[ends[:, 1]], axis=1)
    pairs = np.sort(ridges[inside][length > _MIN_RIDGE], axis=1)
    order = np.lexsort((pairs[:, 1], pairs[:, 0]))
    return BoundedVoronoi(cells=cells, neighbours=pairs[order].astype(np.intp))


class VoronoiDiagram:
    """qhull's diagram of the generators mirrored across the walls, built once, read twice.

    Args:
        points: Generators, strictly inside the square and pairwise distinct. Shape (n, 2) [m].
        size: Side of the square [m].
        memo: The run's memo of the generators' plain ridges, shared with the tick's other
            readers of the same points (the partition tracker); None: computed here.
        plain: Read the neighbours off the plain diagram at any number of generators, not
            only above ``PLAIN_DIAGRAM_ABOVE`` (the same pairs, the mirror where rounding
            could tell them apart; the cells are the mirror's below the threshold).

    Raises:
        ValueError: If qhull fails (coincident generators).
    """

    def __init__(
        self,
        points: np.ndarray,
        size: float = 1.0,
        *,
        memo: RidgeMemo | None = None,
        plain: bool = False,
    ) -> None:
        self._points = points = np.asarray(points, dtype=float)
        self.n, self.size, self._memo = len(points), size, memo
        self._full: Voronoi | None = None
        self._pairs: np.ndarray | None = None
        if self.n < 2:  # one cell is the whole square; no diagram to build
            self._pairs = np.zeros((0, 2), dtype=np.intp)
            return
        if plain or self.n > PLAIN_DIAGRAM_ABOVE:
            self._pairs = _clipped_neighbours(points, size, memo)
        if self._pairs is None:
            self._full = qhull_voronoi(_mirrored(points, size))

    @cached_property
    def neighbours(self) -> np.ndarray:
        """Pairs (i < j) of cells that share a boundary segment, sorted. Shape (p, 2) int."""
        if self._pairs is not None:
            return self._pairs
        assert self._full is not None
        return _neighbours(self._full, self.n)

    @cached_property
    def cells(self) -> list[np.ndarray]:
        """The cells clipped to the square, counter-clockwise: :func:`bounded_voronoi`'s to the
        bit up to ``PLAIN_DIAGRAM_ABOVE`` generators, and above it cut from the square by the
        plain diagram's neighbours (:func:`_clipped_cells`), equal to within rounding."""
        if self.n < 2:
            return [_square(self.size)] if self.n else []
        if self._full is None:  # only the plain diagram was built
            # Below the threshold (plain=True) the cells stay the mirror's, to the bit.
            if self.n > PLAIN_DIAGRAM_ABOVE:
                cells = _clipped_cells(self._points, self.size, self._memo)
                if cells is not None:
                    return cells
            self._full = qhull_voronoi(_mirrored(self._points, self.size))
        return _cells(self._full, self.n, self.size)

    def lazy_cells(self) -> LazyCells:
        """The cells as a sequence that builds them on first access (see :class:`LazyCells`)."""
        return LazyCells(self)


class LazyCells(Sequence[np.ndarray]):
    """A diagram's cells (Voronoi, or power: ``partition.power_ridges.PowerCells``), built when
    first read: a policy that needs only the neighbours hands these on, and an observer that
    draws the cells pays for them only on the ticks it draws."""

    def __init__(self, diagram: VoronoiDiagram | PowerCells) -> None:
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


class DeferredCells(Sequence[np.ndarray]):
    """The exact Voronoi cells of ``points`` in the square, diagram and all built when first
    read (:attr:`VoronoiDiagram.cells`); the tick's state holds these where the policy computed
    no cells, so that a run nobody draws builds none.

    Args:
        points: Generators. Shape (n, 2) [m].
        size: Side of the square [m].
        memo: The run's memo of the plain ridges (see :class:`VoronoiDiagram`), or None.

    Reading them raises ValueError if qhull fails (coincident generators).
    """

    def __init__(self, points: np.ndarray, size: float, memo: RidgeMemo | None = None) -> None:
        self._points, self._size, self._memo = points, size, memo

    @cached_property
    def _cells(self) -> list[np.ndarray]:
        return VoronoiDiagram(self._points, self._size, memo=self._memo).cells

    def __len__(self) -> int:
        return len(self._points)

    @overload
    def __getitem__(self, index: int) -> np.ndarray: ...

    @overload
    def __getitem__(self, index: slice) -> list[np.ndarray]: ...

    def __getitem__(self, index: int | slice) -> np.ndarray | list[np.ndarray]:
        return self._cells[index]

    def __iter__(self) -> Iterator[np.ndarray]:
        return iter(self._cells)


def _plain_ridges(points: np.ndarray, size: float, memo: RidgeMemo | None) -> Ridges | None:
    """The generators' own ridges as far as 2 ``size`` (the memo's, if given; a disk holding
    the square), or None where qhull fails on them."""
    try:
        return ridges(points, 2.0 * size) if memo is None else memo.ridges(points, 2.0 * size)
    except ValueError:  # collinear generators: the mirror's diagram is not
        return None


def _clipped_neighbours(
    points: np.ndarray, size: float, memo: RidgeMemo | None
) -> np.ndarray | None:
    """:func:`_neighbours` of the full mirror, from the generators' own diagram: the pairs
    whose ridge, clipped to the square, is longer than _MIN_RIDGE (inside the square the
    clipped cells are the mirror's cells). None where rounding could tell the two apart: an
    unsound diagram (see :class:`~masnet_mj.voronoi_ridges.Ridges`), or a ridge clipped to
    less than DEGENERATE_RIDGE, where qhull's merging depends on the whole point set."""
    if len(points) < 3:
        return None
    diagram = _plain_ridges(points, size, memo)
    if diagram is None or not diagram.sound:
        return None
    length = _clipped_lengths(diagram.ends, size)
    if ((length > 0.0) & (length < DEGENERATE_RIDGE)).any():
        return None
    pairs = np.sort(diagram.pairs[length > _MIN_RIDGE], axis=1)
    order = np.lexsort((pairs[:, 1], pairs[:, 0]))
    return pairs[order].astype(np.intp)


def _clipped_cells(
    points: np.ndarray, size: float, memo: RidgeMemo | None
) -> list[np.ndarray] | None:
    """The cells clipped to the square, each the square cut by the half-planes of its plain
    diagram's ridges (:mod:`~masnet_mj.halfplanes`): a cell is the intersection of the
    half-planes of its Delaunay neighbours, and within the square that is its clipped cell.
    6-8 ms at 1000 generators with the tick's ridges memoised (11-12 ms with qhull), where the
    full mirror's qhull of 5000 points alone is ~25 ms (docs/swarm.md).

    A pair that qhull's merging drops (near-co-circular generators) has a ridge of length
    ~0, whose half-plane cuts nothing; a pair too many cuts nothing either. None where a
    generator has no ridge (qhull dropped it: it coincides with another) or qhull fails.
    """
    diagram = _plain_ridges(points, size, memo)
    if diagram is None or not np.bincount(diagram.pairs.ravel(), minlength=len(points)).all():
        return None
    # A ridge wholly outside the square bounds no clipped cell: were a point of the square
    # beyond its line in the cell without it, the segment from the generator to that point
    # would cross the line inside both the square and the cell, i.e. on the ridge.
    pairs = diagram.pairs[_clipped_lengths(diagram.ends, size) > 0.0]
    owner = np.concatenate([pairs[:, 0], pairs[:, 1]])
    other = np.concatenate([pairs[:, 1], pairs[:, 0]])
    # Closer to the owner than to the other: (x - midpoint) . (other - owner) <= 0.
    normal = points[other] - points[owner]
    offset = np.einsum("ij,ij->i", normal, 0.5 * (points[owner] + points[other]))
    return clip_square(size, len(points), owner, normal, offset)


def _clipped_lengths(ends: np.ndarray, size: float) -> np.ndarray:
    """Length of each segment inside the square (0, size)^2 (Liang-Barsky). Shape (k,) [m].

    Args:
        ends: Segments. Shape (k, 2, 2) [m]: segment, end, (x, y).
    """
    start, step = ends[:, 0], ends[:, 1] - ends[:, 0]
    enter, leave = np.zeros(len(ends)), np.ones(len(ends))
    outside = np.zeros(len(ends), dtype=bool)
    with np.errstate(divide="ignore", invalid="ignore"):
        for axis in range(2):
            for p, q in ((-step[:, axis], start[:, axis]), (step[:, axis], size - start[:, axis])):
                outside |= (p == 0.0) & (q < 0.0)  # parallel to this wall, beyond it
                t = q / p
                enter = np.where(p < 0.0, np.maximum(enter, t), enter)
                leave = np.where(p > 0.0, np.minimum(leave, t), leave)
    inside = ~outside & (leave > enter)
    return np.where(inside, (leave - enter) * np.hypot(step[:, 0], step[:, 1]), 0.0)


def _neighbours(vor: Voronoi, n: int) -> np.ndarray:
    """Pairs (i < j) of the first ``n`` generators whose ridge is longer than _MIN_RIDGE."""
    ridges = vor.ridge_points
    inside = (ridges[:, 0] < n) & (ridges[:, 1] < n)
    # In 2-D every ridge has two vertex ids (-1 for a vertex at infinity); ridges between
    # two original generators are bounded, since the mirror images surround them.
    ends = np.asarray(vor.ridge_vertices, dtype=np.intp).reshape(-1, 2)[inside]
    length = np.linalg.norm(vor.vertices[ends[:, 0]] - vor.vertices[ends[:, 1]], axis=1)
    pairs = np.sort(ridges[inside][length > _MIN_RIDGE], axis=1)
    order = np.lexsort((pairs[:, 1], pairs[:, 0]))
    return pairs[order].astype(np.intp)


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
