"""What each robot can know at a tick, as fixed-size arrays: the learning environments' view.

Plain numpy and scipy: neither gymnasium, MuJoCo nor Rerun is imported here. Every array has
the robots on its first axis, in the order of the scenario's robots:

====================  ==============  ==========================================================
component             shape           meaning, units, bounds
====================  ==============  ==========================================================
``position``          (n, 2)          the robot's position p_i [m], in [0, size]
``velocity``          (n, 2)          its velocity [m/s], unbounded
``neighbours``        (n, k, 2)       its neighbours' positions relative to it, p_j - p_i [m],
                                      nearest first, zero where ``neighbour_mask`` is 0;
                                      in [-size, size]
``neighbour_mask``    (n, k)          1 for a neighbour in that slot, 0 for an empty slot
``workload``          (n,)            its workload M_i (eq. 4 times the sensor's area)
                                      [density m^2], >= 0
``neighbour_workloads`` (n, k)        each neighbour's workload, 0 in an empty slot, >= 0
``local_map``         (n, K, K)       the readings of the sensors nearest to a K x K grid of
                                      points centred on the robot, ``map_side`` [m] wide, row 0
                                      at the lowest y; 0 outside the arena; >= 0 [density]
====================  ==============  ==========================================================

A robot's neighbours are its eternal links and the robots whose cells border its own, those
within ``comm_radius`` of it, at most ``k`` of them (the nearest). The cells' borders are the
sensors' (:meth:`Observer.bordering`): on a sensor grid, two cells border where sensors of
the two lie side by side (the discrete partition's neighbours, which the network itself can
know); with randomly placed sensors, the robots' Delaunay edges. The local map is
CoverageControl's idea (a robot's own window on the sensed density) on masnet-mj's sensors: a
robot reads what its nearby sensors report, nothing of the density's formula.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from scipy.spatial import Delaunay, QhullError, cKDTree

from masnet_mj.partition.raster import SensorGrid

#: The components' names, in the order the tables above give them.
COMPONENTS = (
    "position",
    "velocity",
    "neighbours",
    "neighbour_mask",
    "workload",
    "neighbour_workloads",
    "local_map",
)


#: Up to this many robots the neighbours are sorted in an n x n matrix, above it pair by pair.
DENSE_NEIGHBOURS_UP_TO = 64


class ObservationShape(NamedTuple):
    """The fixed sizes of an observation.

    Attributes:
        neighbours: Neighbour slots per robot, k.
        map_cells: Side of the local map in cells, K.
        map_side: Side of the local map [m].
        comm_radius: Farthest neighbour a robot hears [m] (inf: any).
    """

    neighbours: int = 6
    map_cells: int = 8
    map_side: float = 0.25
    comm_radius: float = float("inf")


class Observer:
    """Builds the robots' observations from the network's state.

    Args:
        sensors: The sensors' positions. Shape (m, 2) [m].
        arena_size: Side of the arena [m].
        shape: The fixed sizes.
    """

    def __init__(self, sensors: np.ndarray, arena_size: float, shape: ObservationShape) -> None:
        self.shape = shape
        self.size = arena_size
        # On a grid the nearest sensor is the nearest column's and row's (squared distance
        # is separable): two binary searches instead of a KD-tree query.
        self._grid = SensorGrid.of(sensors)
        self._tree = cKDTree(sensors) if self._grid is None else None
        # The map's sample points about the origin: K x K cell centres, row 0 lowest y.
        k, side = shape.map_cells, shape.map_side
        offsets = (np.arange(k) + 0.5) / k * side - side / 2
        self._axis = offsets  # (K,): the same along x and y
        ox, oy = np.meshgrid(offsets, offsets)  # rows follow y, columns x
        self._offsets = np.stack([ox.ravel(), oy.ravel()], axis=1)  # (K*K, 2)

    def local_maps(self, positions: np.ndarray, readings: np.ndarray) -> np.ndarray:
        """The local maps of every robot. Shape (n, K, K) [density]."""
        k = self.shape.map_cells
        if self._grid is not None:
            # The map's points form a K x K grid of their own: the nearest column of each of
            # its K x values and the nearest row of each of its K y values say it all.
            xs = positions[:, 0:1] + self._axis  # (n, K)
            ys = positions[:, 1:2] + self._axis
            columns = _nearest_index(self._grid.xs, xs)
            rows = _nearest_index(self._grid.ys, ys)
            nearest = rows[:, :, None] * len(self._grid.xs) + columns[:, None, :]
            values = readings[nearest]  # (n, K rows (y), K columns (x))
            inside_x = (xs >= 0.0) & (xs <= self.size)
            inside_y = (ys >= 0.0) & (ys <= self.size)
            # No sensor reports from beyond the walls.
            return np.where(inside_y[:, :, None] & inside_x[:, None, :], values, 0.0)
        assert self._tree is not None
        points = (positions[:, None, :] + self._offsets[None, :, :]).reshape(-1, 2)
        _, nearest = self._tree.query(points)
        outside = np.any((points < 0.0) | (points > self.size), axis=1)
        values = np.where(outside, 0.0, readings[nearest])
        return values.reshape(len(positions), k, k)

    def bordering(self, positions: np.ndarray, assignment: np.ndarray) -> np.ndarray:
        """Robot pairs whose cells border each other. Shape (p, 2) int, each pair once or more.

        Args:
            positions: Shape (n, 2) [m]; read only without a sensor grid (Delaunay edges).
            assignment: Each sensor's robot. Shape (m,) int.
        """
        if self._grid is None:
            return delaunay_edges(positions)
        cells = assignment.reshape(len(self._grid.ys), len(self._grid.xs))
        left, right = cells[:, :-1], cells[:, 1:]  # sensors side by side
        below, above = cells[:-1], cells[1:]  # one above the other
        across = left != right
        up = below != above
        # Only the few sensors on a border are gathered: the masks are the one full pass.
        a = np.concatenate([left[across], below[up]])
        b = np.concatenate([right[across], above[up]])
        n = max(len(positions), 1)
        keys = np.unique(np.minimum(a, b) * n + np.maximum(a, b))
        return np.stack([keys // n, keys % n], axis=1)

    def neighbour_slots(self, positions: np.ndarray, links: np.ndarray) -> np.ndarray:
        """Each robot's neighbours within the radius, nearest first, -1 in an empty slot.

        Args:
            positions: Shape (n, 2) [m].
            links: Robot pairs (i, j), either order, duplicates allowed. Shape (p, 2) int.

        Returns:
            Shape (n, k) int.
        """
        n, k = len(positions), self.shape.neighbours
        slots = np.full((n, k), -1, dtype=np.intp)
        if len(links) == 0 or k == 0:
            return slots
        if n <= DENSE_NEIGHBOURS_UP_TO:
            return self._dense_slots(positions, links, slots)
        a = np.concatenate([links[:, 0], links[:, 1]])
        b = np.concatenate([links[:, 1], links[:, 0]])
        keys = np.unique(a * n + b)  # directed pairs, each once (one key each: fast)
        pairs = np.stack([keys // n, keys % n], axis=1)
        pairs = pairs[pairs[:, 0] != pairs[:, 1]]
        distance = np.linalg.norm(positions[pairs[:, 1]] - positions[pairs[:, 0]], axis=1)
        heard = distance <= self.shape.comm_radius
        pairs, distance = pairs[heard], distance[heard]
        # Sorted by robot, then distance (then index, for ties): each robot's first k.
        order = np.lexsort((pairs[:, 1], distance, pairs[:, 0]))
        pairs = pairs[order]
        first = np.searchsorted(pairs[:, 0], np.arange(n))
        rank = np.arange(len(pairs)) - first[pairs[:, 0]]
        kept = rank < k
        slots[pairs[kept, 0], rank[kept]] = pairs[kept, 1]
        return slots

    def _dense_slots(
        self, positions: np.ndarray, links: np.ndarray, slots: np.ndarray
    ) -> np.ndarray:
        """:meth:`neighbour_slots` with an n x n distance matrix: fewer, larger numpy calls."""
        n, k = slots.shape
        linked = np.zeros((n, n), dtype=bool)
        linked[links[:, 0], links[:, 1]] = linked[links[:, 1], links[:, 0]] = True
        np.fill_diagonal(linked, False)
        offsets = positions[None, :, :] - positions[:, None, :]
        distance = np.sqrt(np.einsum("ijk,ijk->ij", offsets, offsets))
        distance = np.where(linked & (distance <= self.shape.comm_radius), distance, np.inf)
        # A stable sort: equal distances keep the lower index first, as the sparse path.
        order = np.argsort(distance, axis=1, kind="stable")[:, :k]
        heard = np.isfinite(np.take_along_axis(distance, order, axis=1))
        slots[:, : order.shape[1]] = np.where(heard, order, -1)
        return slots

    def observe(
        self,
        positions: np.ndarray,
        velocities: np.ndarray,
        workloads: np.ndarray,
        readings: np.ndarray,
        links: np.ndarray,
    ) -> dict[str, np.ndarray]:
        """Every robot's observation, by component (see the module's table), float32.

        Args:
            positions: Shape (n, 2) [m].
            velocities: Shape (n, 2) [m/s].
            workloads: Shape (n,) [density m^2].
            readings: The sensors' readings this tick. Shape (m,) [density].
            links: The robots' links this tick (temporary and eternal). Shape (p, 2) int.
        """
        slots = self.neighbour_slots(positions, links)
        mask = slots >= 0
        safe = np.where(mask, slots, 0)
        relative = np.where(mask[..., None], positions[safe] - positions[:, None, :], 0.0)
        return {
            "position": positions.astype(np.float32),
            "velocity": velocities.astype(np.float32),
            "neighbours": relative.astype(np.float32),
            "neighbour_mask": mask.astype(np.float32),
            "workload": workloads.astype(np.float32),
            "neighbour_workloads": np.where(mask, workloads[safe], 0.0).astype(np.float32),
            "local_map": self.local_maps(positions, readings).astype(np.float32),
        }


def delaunay_edges(positions: np.ndarray) -> np.ndarray:
    """The points' Delaunay edges (their unbounded Voronoi neighbours). Shape (p, 2) int."""
    n = len(positions)
    if n < 3:
        return np.array([[0, 1]], dtype=np.intp) if n == 2 else np.zeros((0, 2), dtype=np.intp)
    try:
        starts, ends = Delaunay(positions).vertex_neighbor_vertices
    except (QhullError, ValueError):  # collinear or coincident points
        return np.zeros((0, 2), dtype=np.intp)
    return np.stack([np.repeat(np.arange(n), np.diff(starts)), ends], axis=1)


def _nearest_index(coordinates: np.ndarray, values: np.ndarray) -> np.ndarray:
    """Index of the nearest of increasing ``coordinates`` to each value (the lower on a tie)."""
    above = np.clip(np.searchsorted(coordinates, values), 1, len(coordinates) - 1)
    below = above - 1
    nearer_below = values - coordinates[below] <= coordinates[above] - values
    return np.where(nearer_below, below, above)


__all__ = ["COMPONENTS", "ObservationShape", "Observer"]
