"""The ridges of a power diagram, from the lower convex hull of the lifted generators.

Generator i with weight w_i, lifted to (x_i, y_i, |p_i|^2 - w_i), has power |q - p_i|^2 - w_i
= |q|^2 - (2 q . p_i - |p_i|^2 + w_i) at q; the power diagram (q to the generator of least
power) is the projection of the lower convex hull of the lifted points (Aurenhammer 1987). A
lower facet (triangle i, j, k) is a power vertex, the point v of equal power to its three
generators; two lower facets sharing the edge (i, j) bound the ridge between i and j, the
segment from one vertex to the other; a lower facet whose edge borders an upper facet has an
unbounded ridge, a ray from its vertex perpendicular to the edge (p_i, p_j), away from the
facet's third generator. A generator whose lifted point lies above the lower hull has an empty
cell and no ridge.

The vertices are solved here from the generators (two equal-power equations), not read off
qhull's plane equations. The result is a :class:`~masnet_mj.voronoi_ridges.Ridges`, the form
:func:`~masnet_mj.partition.raster.raster_nearest` reads; with every weight equal it is the
Voronoi diagram's (:func:`~masnet_mj.voronoi_ridges.ridges`). Plain numpy and scipy.
"""

from __future__ import annotations

from functools import cached_property

import numpy as np
from scipy.spatial import ConvexHull, QhullError

from masnet_mj.halfplanes import clip_square
from masnet_mj.voronoi_ridges import Ridges, ray_segments

#: A diagram with a ridge shorter than this [m] is near-degenerate (as in
#: :mod:`~masnet_mj.voronoi_ridges`): qhull's triangulated facets there depend on rounding.
DEGENERATE_RIDGE = 1e-6
#: A facet whose unit normal has |z| below this is vertical: collinear generators on the hull.
_VERTICAL = 1e-12


def power_ridges(points: np.ndarray, weights: np.ndarray, radius: float) -> Ridges:
    """The power diagram's ridges, rays cut beyond the disk of ``radius`` about the origin.

    ``sound`` is False where the raster cannot trust the diagram: a ridge shorter than
    :data:`DEGENERATE_RIDGE`, two generators at the same point (qhull keeps one of them,
    whatever the weights), a generator that qhull set aside as coplanar with a lower facet
    (its cell could be a sliver qhull did not build), or a near-vertical lower facet.

    Args:
        points: Generators p_i, at least 3, not all collinear. Shape (n, 2) [m].
        weights: w_i. Shape (n,) [m^2].
        radius: The disk about the origin that the ridges must cross [m].

    Raises:
        ValueError: If qhull fails (all generators collinear, or every lifted point coplanar).
    """
    points = np.asarray(points, dtype=float)
    height = np.einsum("ij,ij->i", points, points) - np.asarray(weights, dtype=float)
    try:
        hull = ConvexHull(np.column_stack([points, height]), qhull_options="Qt Qc")
    except QhullError as exc:
        raise ValueError(f"power diagram failed (collinear generators?): {exc}") from None
    normal_z = hull.equations[:, 2]
    lower = normal_z < 0.0
    facets = np.flatnonzero(lower)
    simplices = hull.simplices
    vertex = np.full((len(simplices), 2), np.nan)
    vertex[facets] = _power_vertices(points, height, simplices[facets])
    # Each lower facet's three edges: edge t is opposite the facet's vertex t.
    facet = np.repeat(facets, 3)
    opposite = np.tile(np.arange(3), len(facets))
    other = hull.neighbors[facet, opposite]
    ends_of_edge = simplices[facet][:, [[1, 2], [0, 2], [0, 1]]][np.arange(len(facet)), opposite]
    shared = lower[other]
    finite = shared & (facet < other)  # each ridge between two lower facets once
    ray = ~shared
    pairs = np.concatenate([ends_of_edge[finite], ends_of_edge[ray]]).astype(np.intp)
    ends = np.empty((len(pairs), 2, 2))
    k = int(finite.sum())
    ends[:k, 0], ends[:k, 1] = vertex[facet[finite]], vertex[other[finite]]
    edge, third = ends_of_edge[ray], simplices[facet[ray], opposite[ray]]
    # Away from the facet's third generator, which is on the inner side of a hull edge.
    ends[k:] = ray_segments(
        vertex[facet[ray]], points[edge[:, 0]], points[edge[:, 1]], points[third], radius
    )
    length = np.hypot(*(ends[:k, 1] - ends[:k, 0]).T)
    coplanar = hull.coplanar  # (point, facet, vertex) per point qhull did not keep
    distinct = len(np.unique(points, axis=0)) == len(points)
    sound = bool(
        distinct
        and not (length < DEGENERATE_RIDGE).any()
        and not (np.abs(normal_z[lower]) < _VERTICAL).any()
        and not (len(coplanar) and lower[coplanar[:, 1]].any())
    )
    pairs.flags.writeable = ends.flags.writeable = False
    return Ridges(pairs, ends, sound)


class PowerCells:
    """The power cells clipped to the square (0, size)^2, built on first access: what a
    recording draws for a policy whose robots serve power cells
    (:class:`~masnet_mj.voronoi.LazyCells` reads it).

    Each cell is the square cut by the half-planes of the robot's power-diagram neighbours
    (:func:`power_ridges`' pairs), {q : 2 q . (p_b - p_a) <= |p_b|^2 - w_b - |p_a|^2 + w_a}; a
    robot with no ridge has an empty cell. For drawing, not for deciding: a near-degenerate
    diagram is used as it is (qhull's triangulated facets keep every pair, a dropped one's
    ridge being ~0 long), and without a diagram (fewer than 3 robots, collinear robots) every
    pair cuts.

    Args:
        points: Robot positions p_i. Shape (n, 2) [m].
        weights: Power weights w_i. Shape (n,) [m^2].
        size: Side of the square [m].
    """

    def __init__(self, points: np.ndarray, weights: np.ndarray, size: float) -> None:
        self._points = np.array(points, dtype=float)
        self._weights = np.array(weights, dtype=float)
        self.size = float(size)
        self.n = len(self._points)

    @cached_property
    def cells(self) -> list[np.ndarray]:
        """Counter-clockwise polygons, each shape (k, 2) [m]; shape (0, 2) where empty."""
        p, w = self._points, self._weights
        try:
            pairs = power_ridges(p, w, 2.0 * self.size).pairs if self.n >= 3 else None
        except ValueError:  # collinear robots: no diagram
            pairs = None
        if pairs is None:
            pairs = np.column_stack(np.triu_indices(self.n, k=1)).astype(np.intp)
        owner = np.concatenate([pairs[:, 0], pairs[:, 1]])
        other = np.concatenate([pairs[:, 1], pairs[:, 0]])
        normal = 2.0 * (p[other] - p[owner])
        lifted = np.einsum("ij,ij->i", p, p) - w
        cells = clip_square(self.size, self.n, owner, normal, lifted[other] - lifted[owner])
        # A robot without a ridge has an empty cell (clip_square would leave it the square).
        alone = np.bincount(owner, minlength=self.n) == 0
        return [np.zeros((0, 2)) if alone[i] and self.n > 1 else c for i, c in enumerate(cells)]


def _power_vertices(points: np.ndarray, height: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """The point of equal power to each triangle's three generators, shape (t, 2) [m]:
    2 v . (p_j - p_i) = h_j - h_i for j, k (h = |p|^2 - w), by Cramer's rule. (A lower facet's
    generators are not collinear: its normal is not horizontal.)"""
    i, j, k = triangles.T
    a, b = points[j] - points[i], points[k] - points[i]
    rhs_a, rhs_b = 0.5 * (height[j] - height[i]), 0.5 * (height[k] - height[i])
    det = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
    x = (rhs_a * b[:, 1] - rhs_b * a[:, 1]) / det
    y = (a[:, 0] * rhs_b - b[:, 0] * rhs_a) / det
    return np.column_stack([x, y])
