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

import functools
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
        eternal: The eternal links, robot pairs (i, j) held for the whole episode, read by
            :meth:`observe_tick`. Shape (e, 2) int; None: none.
        robots: The number of robots :meth:`observe_tick` observes, n (the eternal links'
            indices are below it).

    Raises:
        ValueError: An eternal link names a robot beyond ``robots``.
    """

    def __init__(
        self,
        sensors: np.ndarray,
        arena_size: float,
        shape: ObservationShape,
        eternal: np.ndarray | None = None,
        robots: int = 0,
    ) -> None:
        self.shape = shape
        self.size = arena_size
        # On a grid the nearest sensor is the nearest column's and row's (squared distance
        # is separable): two binary searches instead of a KD-tree query.
        self._grid = SensorGrid.of(sensors)
        self._tree = cKDTree(sensors) if self._grid is None else None
        # A square grid's rows and columns are at the same coordinates: one search for both.
        self._square = self._grid is not None and np.array_equal(self._grid.xs, self._grid.ys)
        # The map's sample points about the origin: K x K cell centres, row 0 lowest y.
        k, side = shape.map_cells, shape.map_side
        offsets = (np.arange(k) + 0.5) / k * side - side / 2
        self._axis = offsets  # (K,): the same along x and y
        ox, oy = np.meshgrid(offsets, offsets)  # rows follow y, columns x
        self._offsets = np.stack([ox.ravel(), oy.ravel()], axis=1)  # (K*K, 2)
        self._eternal = np.zeros((0, 2), dtype=np.intp) if eternal is None else eternal
        if len(self._eternal) and int(self._eternal.max()) >= robots:
            raise ValueError(
                f"eternal links name robot {int(self._eternal.max())}, but robots = {robots}"
            )
        # The eternal links as an n x n matrix, the dense path's start each tick.
        self._eternal_matrix = np.zeros((robots, robots), dtype=bool)
        self._eternal_matrix[self._eternal[:, 0], self._eternal[:, 1]] = True
        self._eternal_matrix |= self._eternal_matrix.T
        np.fill_diagonal(self._eternal_matrix, False)

    def local_maps(self, positions: np.ndarray, readings: np.ndarray) -> np.ndarray:
        """The local maps of every robot. Shape (n, K, K) [density]."""
        k = self.shape.map_cells
        if self._grid is not None:
            # The map's points form a K x K grid of their own: the nearest column of each of
            # its K x values and the nearest row of each of its K y values say it all.
            points = positions[:, :, None] + self._axis  # (n, 2 (x, y), K)
            if self._square:
                nearest_xy = _nearest_index(self._grid.xs, points)
                columns, rows = nearest_xy[:, 0], nearest_xy[:, 1]
            else:
                columns = _nearest_index(self._grid.xs, points[:, 0])
                rows = _nearest_index(self._grid.ys, points[:, 1])
            nearest = rows[:, :, None] * len(self._grid.xs) + columns[:, None, :]
            values = readings[nearest]  # (n, K rows (y), K columns (x))
            inside = (points >= 0.0) & (points <= self.size)
            # No sensor reports from beyond the walls.
            return np.where(inside[:, 1, :, None] & inside[:, 0, None, :], values, 0.0)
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
        a, b = self._border_sensors(assignment, len(positions))
        n = max(len(positions), 1)
        a, b = assignment[a], assignment[b]
        keys = np.unique(np.minimum(a, b) * n + np.maximum(a, b))
        return np.stack([keys // n, keys % n], axis=1)

    def _border_sensors(self, assignment: np.ndarray, robots: int) -> tuple[np.ndarray, np.ndarray]:
        """The grid's pairs of sensors side by side (or one above the other) in two cells, as
        two index arrays of the same length (the row-major sensors of :class:`SensorGrid`).

        Args:
            assignment: Each sensor's robot, in [0, robots). Shape (m,) int.
            robots: The number of robots, n.
        """
        assert self._grid is not None
        nx = len(self._grid.xs)
        # The one pass over every sensor: on the narrowest integers that hold the robots'
        # indices, the comparisons read an eighth of the memory (one cast reads it all once).
        if robots <= 128:  # indices up to np.int8's largest (np.iinfo costs a call)
            assignment = assignment.astype(np.int8)
        elif robots <= 32768:
            assignment = assignment.astype(np.int16)
        # On the flat, row-major array, contiguous passes: a sensor and the next one, except
        # at a row's end (the next is the following row's first); a sensor and the one above.
        across = assignment[:-1] != assignment[1:]
        across[nx - 1 :: nx] = False
        left = np.flatnonzero(across)
        below = np.flatnonzero(assignment[:-nx] != assignment[nx:])
        return np.concatenate([left, below]), np.concatenate([left + 1, below + nx])

    def neighbour_slots(self, positions: np.ndarray, links: np.ndarray) -> np.ndarray:
        """Each robot's neighbours within the radius, nearest first, -1 in an empty slot.

        Args:
            positions: Shape (n, 2) [m].
            links: Robot pairs (i, j), either order, duplicates allowed. Shape (p, 2) int.

        Returns:
            Shape (n, k) int.
        """
        return self._slots(positions, _link_matrix(len(positions), links))[0]

    def _slots(self, positions: np.ndarray, linked: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Each robot's neighbours among those it is linked to, within the radius, nearest
        first (the lower index first at equal distances).

        Args:
            positions: Shape (n, 2) [m].
            linked: Whether robots i and j are linked: symmetric, False on the diagonal.
                Shape (n, n) bool.

        Returns:
            The slots, shape (n, k) int, -1 in an empty slot, and the neighbours' offsets
            p_j - p_i, shape (n, k, 2) [m], 0 in an empty slot.
        """
        if len(positions) <= DENSE_NEIGHBOURS_UP_TO:
            return self._dense_slots(positions, linked)
        return self._sparse_slots(positions, linked)

    def _dense_slots(
        self, positions: np.ndarray, linked: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`_slots` with an n x n distance matrix: fewer, larger numpy calls."""
        n, k = len(positions), self.shape.neighbours
        offsets = positions[None, :, :] - positions[:, None, :]  # [i, j]: p_j - p_i
        distance = np.sqrt(np.einsum("ijk,ijk->ij", offsets, offsets))
        if self.shape.comm_radius < np.inf:
            linked = linked & (distance <= self.shape.comm_radius)
        # Without a radius a NaN distance (a diverged robot) is kept: sorted after every inf,
        # and not heard, as a NaN beyond a radius is not.
        distance = np.where(linked, distance, np.inf)
        # A stable sort: equal distances keep the lower index first, as the sparse path.
        order = np.argsort(distance, axis=1, kind="stable")[:, :k]
        rows = _rows(n)
        heard = distance[rows, order] < np.inf
        slots = np.where(heard, order, -1)
        relative = np.where(heard[:, :, None], offsets[rows, order], 0.0)
        if order.shape[1] < k:  # more slots than robots: the rest are empty
            pad = k - order.shape[1]
            slots = np.pad(slots, ((0, 0), (0, pad)), constant_values=-1)
            relative = np.pad(relative, ((0, 0), (0, pad), (0, 0)))
        return slots, relative

    def _sparse_slots(
        self, positions: np.ndarray, linked: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`_slots` over the linked pairs only (a robot has a few of n)."""
        n, k = len(positions), self.shape.neighbours
        robot, other = np.nonzero(linked)  # each ordered pair once, by robot then other
        offsets = positions[other] - positions[robot]
        distance = np.sqrt(np.einsum("ij,ij->i", offsets, offsets))
        heard = distance <= self.shape.comm_radius
        robot, other, offsets, distance = (
            robot[heard],
            other[heard],
            offsets[heard],
            distance[heard],
        )
        # Sorted by robot, then distance (then index, for ties): each robot's first k.
        order = np.lexsort((other, distance, robot))
        robot, other, offsets = robot[order], other[order], offsets[order]
        rank = np.arange(len(robot)) - np.searchsorted(robot, np.arange(n))[robot]
        kept = rank < k
        robot, rank = robot[kept], rank[kept]
        slots = np.full((n, k), -1, dtype=np.intp)
        slots[robot, rank] = other[kept]
        relative = np.zeros((n, k, 2))
        relative[robot, rank] = offsets[kept]
        return slots, relative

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
        slots, relative = self._slots(positions, _link_matrix(len(positions), links))
        return self._assemble(positions, velocities, workloads, readings, slots, relative)

    def observe_tick(
        self,
        positions: np.ndarray,
        velocities: np.ndarray,
        assignment: np.ndarray,
        workloads: np.ndarray,
        readings: np.ndarray,
    ) -> dict[str, np.ndarray]:
        """:meth:`observe` with the tick's links, the eternal ones and the bordering cells'
        (:meth:`bordering`): the same arrays, the links' matrix built from the border sensors
        without listing the pairs.

        Args:
            positions: Shape (n, 2) [m], n = ``robots``.
            velocities: Shape (n, 2) [m/s].
            assignment: Each sensor's robot. Shape (m,) int.
            workloads: Shape (n,) [density m^2].
            readings: The sensors' readings this tick. Shape (m,) [density].

        Raises:
            ValueError: ``positions`` is not of ``robots`` robots.
        """
        n = len(positions)
        if n != len(self._eternal_matrix):
            built = len(self._eternal_matrix)
            raise ValueError(f"observe_tick: {n} robots, but the observer was built for {built}")
        if self._grid is None:
            links = np.concatenate([self._eternal, self.bordering(positions, assignment)])
            return self.observe(positions, velocities, workloads, readings, links)
        a, b = self._border_sensors(assignment, n)
        cell_a, cell_b = assignment[a], assignment[b]  # two different robots, in either order
        linked = self._eternal_matrix.copy()
        linked[cell_a, cell_b] = linked[cell_b, cell_a] = True
        slots, relative = self._slots(positions, linked)
        return self._assemble(positions, velocities, workloads, readings, slots, relative)

    def _assemble(
        self,
        positions: np.ndarray,
        velocities: np.ndarray,
        workloads: np.ndarray,
        readings: np.ndarray,
        slots: np.ndarray,
        relative: np.ndarray,
    ) -> dict[str, np.ndarray]:
        mask = slots >= 0
        return {
            "position": positions.astype(np.float32),
            "velocity": velocities.astype(np.float32),
            "neighbours": relative.astype(np.float32),
            "neighbour_mask": mask.astype(np.float32),
            "workload": workloads.astype(np.float32),
            # A -1 slot reads the last robot's workload: masked to 0.
            "neighbour_workloads": np.where(mask, workloads[slots], 0.0).astype(np.float32),
            "local_map": self.local_maps(positions, readings).astype(np.float32),
        }


@functools.lru_cache(maxsize=8)
def _rows(n: int) -> np.ndarray:
    """Each robot's row index as a column, read-only. Shape (n, 1) int."""
    rows = np.arange(n)[:, None]
    rows.flags.writeable = False
    return rows


def _link_matrix(n: int, links: np.ndarray) -> np.ndarray:
    """Links as an n x n matrix: symmetric, False on the diagonal. Shape (n, n) bool."""
    linked = np.zeros((n, n), dtype=bool)
    linked[links[:, 0], links[:, 1]] = linked[links[:, 1], links[:, 0]] = True
    np.fill_diagonal(linked, False)
    return linked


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
    # Integer bounds in place (np.clip's wrapper costs more than the work at these sizes).
    above = np.searchsorted(coordinates, values)
    np.minimum(above, len(coordinates) - 1, out=above)
    np.maximum(above, 1, out=above)
    nearer_below = values - coordinates[above - 1] <= coordinates[above] - values
    above -= nearer_below  # the one below where it is nearer
    return above


__all__ = ["COMPONENTS", "ObservationShape", "Observer"]
