"""Many convex polygons, each the square (0, size)^2 cut by its own set of half-planes, clipped
all at once.

Sutherland–Hodgman clipping, vectorised across polygons: at step k every polygon that has a
k-th half-plane is clipped by it, all in one pass over one flat array of vertices, so the cost
is a few array operations per step, and the steps are as many as the most half-planes any one
polygon has (its Voronoi neighbours, for a cell). A vertex on a half-plane's line is kept, and a
point of intersection is added only where an edge's ends lie strictly on either side, so a line
through a vertex adds no duplicate.

Plain numpy: neither mujoco nor rerun is imported here.
"""

from __future__ import annotations

import numpy as np


def clip_square(
    size: float, count: int, owner: np.ndarray, normal: np.ndarray, offset: np.ndarray
) -> list[np.ndarray]:
    """The square cut by each polygon's half-planes {x : normal . x <= offset}.

    Args:
        size: Side of the square [m].
        count: Number of polygons.
        owner: The polygon each half-plane cuts, in [0, count). Shape (h,) int.
        normal: Each half-plane's outward normal (any length). Shape (h, 2).
        offset: Each half-plane's offset, normal . x at its line. Shape (h,) [m times the
            normal's length].

    Returns:
        One counter-clockwise polygon per polygon, each shape (k, 2) [m]; empty (shape (0, 2))
        where the half-planes leave nothing of the square.
    """
    order = np.argsort(owner, kind="stable")
    owner, normal, offset = owner[order], normal[order], offset[order]
    first = np.searchsorted(owner, np.arange(count))
    rank = np.arange(len(owner)) - first[owner]  # the half-plane's step
    square = np.array([[0.0, 0.0], [size, 0.0], [size, size], [0.0, size]])
    vertices = np.tile(square, (count, 1))
    polygon = np.repeat(np.arange(count), 4)
    for step in range(int(rank.max()) + 1 if len(rank) else 0):
        now = rank == step
        vertices, polygon = _clip_step(
            vertices, polygon, count, owner[now], normal[now], offset[now]
        )
    starts = np.searchsorted(polygon, np.arange(count))
    return np.split(vertices, starts[1:])


def _clip_step(
    vertices: np.ndarray,
    polygon: np.ndarray,
    count: int,
    owner: np.ndarray,
    normal: np.ndarray,
    offset: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """Each polygon of ``owner`` clipped by its one half-plane; the others unchanged.

    Args:
        vertices: Every polygon's vertices in order, polygon after polygon. Shape (v, 2).
        polygon: The polygon of each vertex, sorted. Shape (v,) int.
        count: Number of polygons.
        owner: The polygons clipped, each once. Shape (c,) int.
        normal: Their half-planes' normals. Shape (c, 2).
        offset: Their half-planes' offsets. Shape (c,).

    Returns:
        The new vertices and their polygons, in the same layout.
    """
    plane_normal = np.zeros((count, 2))
    plane_offset = np.full(count, np.inf)  # no half-plane: every vertex inside
    plane_normal[owner], plane_offset[owner] = normal, offset
    side = np.einsum("ij,ij->i", vertices, plane_normal[polygon]) - plane_offset[polygon]
    # The next vertex of each, around its polygon (the last one's is its polygon's first).
    starts = np.flatnonzero(np.diff(polygon, prepend=-1))
    following = np.arange(1, len(polygon) + 1)
    following[np.append(starts[1:], len(polygon)) - 1] = starts
    side_next = side[following]
    kept = side <= 0.0
    crosses = ((side < 0.0) & (side_next > 0.0)) | ((side > 0.0) & (side_next < 0.0))
    t = side[crosses] / (side[crosses] - side_next[crosses])  # strict signs: no zero division
    start = vertices[crosses]
    crossing = start + t[:, None] * (vertices[following[crosses]] - start)
    # Each vertex emits itself if kept, then the crossing on its edge if any, in this order.
    out = np.concatenate([vertices[kept], crossing])
    key = np.concatenate([np.flatnonzero(kept) * 2, np.flatnonzero(crosses) * 2 + 1])
    order = np.argsort(key, kind="stable")
    return out[order], np.concatenate([polygon[kept], polygon[crosses]])[order]
