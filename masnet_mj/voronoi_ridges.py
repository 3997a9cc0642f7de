"""The ridges of the generators' own Voronoi diagram, and the memo that shares them in a tick.

:func:`ridges` reads qhull's diagram of the n generators themselves (not the mirror's 5n of
:mod:`~masnet_mj.voronoi`), its unbounded ridges cut beyond a disk about the origin: the form
that :func:`~masnet_mj.partition.raster.raster_nearest` reads the sensors' cells off, and that
:class:`~masnet_mj.voronoi.VoronoiDiagram` clips to the square above ``PLAIN_DIAGRAM_ABOVE``
generators. Within one control tick the partition tracker, the policy and an observer's cells
all read the robots' ridges; a :class:`RidgeMemo`, one per run and passed to each of them,
lets one qhull diagram serve them all. Plain numpy and scipy.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from scipy.spatial import QhullError, Voronoi

#: A diagram with a ridge shorter than this [m], or a vertex shared by more than three ridges,
#: is near-degenerate: there qhull's merging of facets depends on the whole point set.
DEGENERATE_RIDGE = 1e-6


class Ridges(NamedTuple):
    """The ridges between generators of their (unclipped) Voronoi diagram, as segments that
    reach beyond the square where a ridge is unbounded.

    Attributes:
        pairs: The two generators of each ridge. Shape (k, 2) int.
        ends: Its end points. Shape (k, 2, 2) [m]: ridge, end, (x, y).
        sound: False if a ridge is shorter than 1e-6 m or a vertex joins more than three
            ridges (near-degenerate: qhull's merging of facets may have dropped a ridge), or a
            generator has no ridge (qhull dropped it: it coincides with another).
    """

    pairs: np.ndarray
    ends: np.ndarray
    sound: bool


def ridges(points: np.ndarray, radius: float) -> Ridges:
    """The ridges of the generators' Voronoi diagram, as far as the disk of ``radius`` about
    the origin reaches; computed afresh at every call (:class:`RidgeMemo` keeps one).

    Within the arena these are the bounded diagram's ridges between two generators (a cell
    clipped to the square is the unclipped cell within it), from a diagram of n points rather
    than the mirror's 5n. An unbounded ridge, between two neighbours on the convex hull,
    leaves its finite vertex s perpendicular to the hull edge, away from the generators'
    centroid (which lies strictly inside the hull); it is cut at least |s| + radius from s,
    beyond every point of the disk.

    Args:
        points: Generators, at least 3, not all collinear. Shape (n, 2) [m].
        radius: The disk about the origin that the ridges must cross [m].

    Raises:
        ValueError: If qhull fails (coincident or collinear generators).
    """
    points = np.asarray(points, dtype=float)
    vor = qhull_voronoi(points)
    pairs = vor.ridge_points.astype(np.intp)
    ids = np.asarray(vor.ridge_vertices, dtype=np.intp).reshape(-1, 2)
    ends = vor.vertices[ids]  # a ray's -1 reads the last vertex; replaced below
    ray = np.flatnonzero(np.any(ids < 0, axis=1))
    if len(ray):
        start = vor.vertices[ids[ray].max(axis=1)]
        a, b = points[pairs[ray, 0]], points[pairs[ray, 1]]
        ends[ray] = ray_segments(start, a, b, points.mean(axis=0), radius)
    finite = ids[(ids >= 0).all(axis=1)]
    length = np.linalg.norm(vor.vertices[finite[:, 0]] - vor.vertices[finite[:, 1]], axis=1)
    degree = np.bincount(ids[ids >= 0], minlength=len(vor.vertices))
    # A generator that qhull dropped (it coincides with another) has no ridge.
    every_generator = bool(np.bincount(pairs.ravel(), minlength=len(points)).all())
    sound = every_generator and not ((length < DEGENERATE_RIDGE).any() or (degree > 3).any())
    pairs.flags.writeable = ends.flags.writeable = False  # a memo shares them between readers
    return Ridges(pairs, ends, bool(sound))


class RidgeMemo:
    """The last :func:`ridges` asked of it, handed again to the next reader of the same points.

    One memo per run (episode), passed explicitly to everything that reads the robots' ridges
    in a tick: the partition tracker (sensors on a grid), the policy's
    :class:`~masnet_mj.voronoi.VoronoiDiagram` and the tick's cells. They ask in that order,
    the tracker for the disk holding every sensor, the others for a smaller one, so one qhull
    diagram per tick serves them all. Nothing is shared between runs or threads except through
    a memo passed to both; a memo's one entry is replaced whole, never edited in place.
    """

    def __init__(self) -> None:
        # (points' shape and bytes, radius [m], their ridges), or None before the first call.
        self._last: tuple[tuple[tuple[int, ...], bytes], float, Ridges] | None = None

    def ridges(self, points: np.ndarray, radius: float) -> Ridges:
        """:func:`ridges` of the points: the kept result if it is of the same points (the
        same shape and bytes) and reached at least as far, else computed and kept.

        Args:
            points: Generators, at least 3, not all collinear. Shape (n, 2) [m].
            radius: The disk about the origin that the ridges must cross [m].

        Raises:
            ValueError: If qhull fails (coincident or collinear generators); nothing is kept.
        """
        points = np.asarray(points, dtype=float)
        key = (points.shape, points.tobytes())
        last = self._last
        if last is not None and last[0] == key and last[1] >= radius:
            return last[2]  # rays cut further out still cross the smaller disk
        result = ridges(points, radius)
        self._last = (key, radius, result)
        return result


def ray_segments(
    start: np.ndarray, a: np.ndarray, b: np.ndarray, inside: np.ndarray, radius: float
) -> np.ndarray:
    """Unbounded ridges as segments, shape (r, 2, 2) [m]: each from its finite vertex ``start``
    (shape (r, 2) [m]) perpendicular to its convex-hull edge from ``a`` to ``b`` (shapes (r, 2)
    [m]), away from ``inside``, a point strictly inside the hull (shape (2,) or (r, 2) [m]),
    and |start| + radius long, so past every point of the disk of ``radius`` about the origin.
    """
    edge = b - a
    normal = np.column_stack([-edge[:, 1], edge[:, 0]]) / np.hypot(*edge.T)[:, None]
    outward = np.sign(np.einsum("ij,ij->i", 0.5 * (a + b) - inside, normal))
    reach = np.hypot(*start.T) + radius
    segments = np.empty((len(start), 2, 2))
    segments[:, 0] = start
    segments[:, 1] = start + (outward * reach)[:, None] * normal
    return segments


def qhull_voronoi(points: np.ndarray) -> Voronoi:
    """scipy's (qhull's) Voronoi diagram of the points, shape (n, 2) [m].

    Raises:
        ValueError: If qhull fails (coincident or collinear generators).
    """
    try:
        return Voronoi(points)
    except QhullError as exc:
        raise ValueError(f"Voronoi diagram failed (coincident generators?): {exc}") from None
