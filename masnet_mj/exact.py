"""The exact-boundary baseline (``algorithm = "cvt-exact"``): the CVT of the paper's reference [18].

The paper's section 4.1 compares its boundary-free CVT with the method of its reference [18],
which computes the Voronoi boundaries and assumes each actuator knows the density in its cell.
Here each robot's cell is the exact Voronoi cell of the robots clipped to the arena
(:func:`masnet_mj.voronoi.bounded_voronoi`), and its mass and centroid are integrated over that
polygon from the known density, thresholded as the sensors are: rho(q) = phi(q) where
phi(q) >= s0, else 0. No sensor is read. Plain numpy and scipy.

Quadrature: each convex cell is fanned into triangles, and each triangle integrated with
Radon's 7-point rule (exact for polynomials of degree 5). Where phi is smooth that converges
fast: every triangle is halved (midpoint subdivision into 4 similar quarters) until its longest
edge is at most ``smooth_size``. The threshold makes rho jump by s0 across the contour
phi = s0, where no polynomial rule converges fast, so triangles the contour may cross are halved
further, down to ``edge_size``. "May cross" is a certificate, not a guess from sample points: a
triangle lies wholly on one side when |phi(centroid) - s0| exceeds a bound of |grad phi| over
the triangle (each plume's slope peaks at a known distance from its source) times the distance
from the centroid to its farthest vertex; a triangle wholly below s0 contributes nothing. The
error is then that of the thin band of smallest triangles along the contour, first order in
``edge_size`` with signs that largely cancel. At the defaults, for a contour crossing the
cells, masses come within 1e-5 of the total mass and centroids within 2e-5 m of a much finer
reference (``tests/test_exact.py``), where the 100 x 100 sensor grid's discrete cells are off by
about 2e-3 m; with the paper's field, whose contour barely enters the arena's corners, within
1e-7 m.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from masnet_mj.field import density
from masnet_mj.partition import centroids_from_moments
from masnet_mj.voronoi import bounded_voronoi

# Radon's 7-point rule on a triangle, degree 5: barycentric points and weights summing to 1.
_R15 = np.sqrt(15.0)
_A, _B = (6.0 - _R15) / 21.0, (9.0 + 2.0 * _R15) / 21.0
_C, _D = (6.0 + _R15) / 21.0, (9.0 - 2.0 * _R15) / 21.0
_RULE_POINTS = np.array(
    [
        [1 / 3, 1 / 3, 1 / 3],
        [_A, _A, _B],
        [_A, _B, _A],
        [_B, _A, _A],
        [_C, _C, _D],
        [_C, _D, _C],
        [_D, _C, _C],
    ]
)
_W1, _W2 = (155.0 - _R15) / 1200.0, (155.0 + _R15) / 1200.0
_RULE_WEIGHTS = np.array([9.0 / 40.0, _W1, _W1, _W1, _W2, _W2, _W2])


class Quadrature(NamedTuple):
    """Resolution of the adaptive quadrature.

    Attributes:
        smooth_size: Longest edge of a triangle away from the threshold contour [m].
        edge_size: Longest edge of a triangle that the contour cuts [m].
    """

    smooth_size: float = 0.2
    edge_size: float = 0.005


class ExactPartition(NamedTuple):
    """Exact Voronoi cells of the robots and their integrated masses and centroids.

    Attributes:
        cells: One convex polygon per robot, counter-clockwise. Each shape (k, 2) [m].
        masses: Integral of the thresholded density over each cell. Shape (n,) [density m^2].
        centroids: Its density-weighted centroid; the robot's own position when the cell has
            no mass. Shape (n, 2) [m].
    """

    cells: list[np.ndarray]
    masses: np.ndarray
    centroids: np.ndarray


def exact_partition(
    robots: np.ndarray,
    sources: np.ndarray,
    amplitudes: np.ndarray,
    decays: np.ndarray,
    threshold: float,
    size: float = 1.0,
    quadrature: Quadrature | None = None,
) -> ExactPartition:
    """Cells, masses and centroids from the robots' positions and the known density.

    Args:
        robots: Robot positions, pairwise distinct, inside the arena. Shape (n, 2) [m].
        sources: Source positions mu_j. Shape (s, 2) [m].
        amplitudes: A_j. Shape (s,) [density].
        decays: k_j. Shape (s,) [1/m^2].
        threshold: s0: density below it counts as 0 [density].
        size: Side of the square arena [m].
        quadrature: Resolution of the integration; the defaults of :class:`Quadrature` if None.

    Returns:
        The exact partition.
    """
    robots = np.asarray(robots, dtype=float)
    cells = bounded_voronoi(robots, size).cells
    sums = polygon_moments(
        cells, Plumes(sources, amplitudes, decays), threshold, quadrature or Quadrature()
    )
    masses = sums[:, 0]
    centroids = centroids_from_moments(masses, sums[:, 1:3], robots)
    return ExactPartition(cells=cells, masses=masses, centroids=centroids)


class Plumes:
    """The density phi(q) of :func:`masnet_mj.field.density`, with a bound on its slope.

    The quadrature calls it once per refinement level, on all of that level's points.

    Args:
        sources: mu_j. Shape (s, 2) [m].
        amplitudes: A_j. Shape (s,) [density].
        decays: k_j. Shape (s,) [1/m^2].
    """

    def __init__(self, sources: np.ndarray, amplitudes: np.ndarray, decays: np.ndarray) -> None:
        self.sources = np.asarray(sources, dtype=float).reshape(-1, 2)
        self.sx, self.sy = self.sources[:, 0], self.sources[:, 1]
        self.amplitudes = np.asarray(amplitudes, dtype=float)
        self.decays = np.asarray(decays, dtype=float)
        # Where one plume's slope 2 A k r exp(-k r^2) peaks, and its value there.
        self.peak_r = 1.0 / np.sqrt(2.0 * self.decays)
        self.peak_slope = self._slope(self.peak_r)

    def __call__(self, points: np.ndarray) -> np.ndarray:
        """phi at points. Shape (p,) [density] from (p, 2) [m]."""
        return density(points, self.sources, self.amplitudes, self.decays)

    def slope_bound(self, centres: np.ndarray, radii: np.ndarray) -> np.ndarray:
        """An upper bound of |grad phi| over each disc (centre, radius).

        Over the disc the distance r to a source lies in [d - R, d + R], d the centre's; the
        slope is largest at the peak distance when that is inside, else at the nearer end.

        Args:
            centres: Shape (t, 2) [m].
            radii: Shape (t,) [m].

        Returns:
            Shape (t,) [density/m].
        """
        d = np.hypot(centres[:, 0:1] - self.sx, centres[:, 1:2] - self.sy)  # (t, s)
        r = np.clip(self.peak_r, np.maximum(d - radii[:, None], 0.0), d + radii[:, None])
        return self._slope(r).sum(axis=1)

    def _slope(self, r: np.ndarray) -> np.ndarray:
        return 2.0 * self.amplitudes * self.decays * r * np.exp(-self.decays * r * r)


def polygon_moments(
    polygons: list[np.ndarray],
    field: Plumes,
    threshold: float,
    quadrature: Quadrature | None = None,
) -> np.ndarray:
    """Integrals of rho, rho x and rho y over convex polygons, rho the thresholded field.

    Args:
        polygons: Convex polygons, vertices in order. Each shape (k, 2) [m].
        field: The density.
        threshold: s0: where the field is below it, rho = 0 [density].
        quadrature: Resolution of the integration; the defaults of :class:`Quadrature` if None.

    Returns:
        Per polygon: [integral rho, integral rho x, integral rho y]. Shape (len(polygons), 3).
    """
    quadrature = quadrature or Quadrature()
    sums = np.zeros((len(polygons), 3))
    tri, owner = _fan(polygons)
    while len(tri):
        longest = _longest_edge(tri)
        # Smooth enough for the rule? Halve every triangle larger than smooth_size.
        large = longest > quadrature.smooth_size
        points = np.einsum("pk,tkd->tpd", _RULE_POINTS, tri)  # (t, 7, 2); point 0 the centroid
        phi = field(points.reshape(-1, 2)).reshape(len(tri), len(_RULE_WEIGHTS))
        # Where is the contour phi = s0? A triangle lies wholly on one side when phi at its
        # centroid is further from s0 than the slope bound times the distance to its farthest
        # vertex: a certificate, not a guess from the sample points.
        centre = points[:, 0]
        reach = np.sqrt(np.max(np.sum((tri - centre[:, None]) ** 2, axis=2), axis=1))
        margin = np.abs(phi[:, 0] - threshold) - field.slope_bound(centre, reach) * reach
        may_cut = margin <= 0.0 if threshold > 0.0 else np.zeros(len(tri), dtype=bool)
        below = ~may_cut & (phi[:, 0] < threshold)  # rho = 0 on the whole triangle
        split = large | (may_cut & (longest > quadrature.edge_size))
        done = ~split & ~below
        if np.any(done):
            rho = np.where(phi[done] >= threshold, phi[done], 0.0)
            weight = rho * _RULE_WEIGHTS * _area(tri[done])[:, None]  # (d, 7)
            moments = np.stack(
                [
                    weight.sum(axis=1),
                    np.sum(weight * points[done, :, 0], axis=1),
                    np.sum(weight * points[done, :, 1], axis=1),
                ],
                axis=1,
            )
            for c in range(3):
                sums[:, c] += np.bincount(owner[done], weights=moments[:, c], minlength=len(sums))
        tri, owner = _subdivide(tri[split]), np.repeat(owner[split], 4)
    return sums


def _fan(polygons: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """Each convex polygon fanned into triangles from its first vertex; fewer than 3 give none.

    Returns:
        The triangles, shape (t, 3, 2) [m], and the index of the polygon each belongs to, shape
        (t,) int.
    """
    triangles, owners = [np.zeros((0, 3, 2))], [np.zeros(0, dtype=np.intp)]
    for i, poly in enumerate(polygons):
        poly = np.asarray(poly, dtype=float)
        k = len(poly)
        if k < 3:
            continue
        fan = np.stack([np.repeat(poly[:1], k - 2, axis=0), poly[1:-1], poly[2:]], axis=1)
        triangles.append(fan)
        owners.append(np.full(k - 2, i, dtype=np.intp))
    return np.concatenate(triangles), np.concatenate(owners)


def _area(tri: np.ndarray) -> np.ndarray:
    """Unsigned areas of triangles. Shape (t,) from (t, 3, 2)."""
    e1 = tri[:, 1] - tri[:, 0]
    e2 = tri[:, 2] - tri[:, 0]
    return 0.5 * np.abs(e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0])


def _longest_edge(tri: np.ndarray) -> np.ndarray:
    """Longest edge of each triangle [m]. Shape (t,) from (t, 3, 2)."""
    edges = tri - np.roll(tri, 1, axis=1)
    return np.sqrt(np.max(np.sum(edges * edges, axis=2), axis=1))


def _subdivide(tri: np.ndarray) -> np.ndarray:
    """Midpoint subdivision: each triangle into its 4 similar quarters. (t, 3, 2) -> (4t, 3, 2)."""
    v0, v1, v2 = tri[:, 0], tri[:, 1], tri[:, 2]
    m01, m12, m20 = (v0 + v1) / 2, (v1 + v2) / 2, (v2 + v0) / 2
    children = np.stack(
        [
            np.stack([v0, m01, m20], axis=1),
            np.stack([m01, v1, m12], axis=1),
            np.stack([m20, m12, v2], axis=1),
            np.stack([m01, m12, m20], axis=1),
        ],
        axis=1,
    )
    return children.reshape(-1, 3, 2)
