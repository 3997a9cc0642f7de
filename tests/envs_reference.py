"""The robots' observations built plainly, robot by robot, from their definitions
(docs/learning.md, :mod:`masnet_mj.envs.observations`): the reference the environments'
vectorised build is checked against (tests/test_envs_observations.py).

Slow on purpose: Python sets and loops, a KD-tree over every sensor for the local maps.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import Delaunay, QhullError, cKDTree

from masnet_mj.envs.observations import ObservationShape
from masnet_mj.partition.raster import SensorGrid


def plain_bordering(
    sensors: np.ndarray, positions: np.ndarray, assignment: np.ndarray
) -> set[tuple[int, int]]:
    """Pairs (i < j) of robots whose cells border: sensors of the two side by side on a
    grid, the robots' Delaunay edges otherwise."""
    grid = SensorGrid.of(sensors)
    pairs: set[tuple[int, int]] = set()
    if grid is None:
        if len(positions) == 2:
            return {(0, 1)}
        if len(positions) < 3:
            return pairs
        try:
            simplices = Delaunay(positions).simplices
        except (QhullError, ValueError):
            return pairs
        for triangle in simplices.tolist():
            for a in range(3):
                for b in range(a + 1, 3):
                    i, j = triangle[a], triangle[b]
                    pairs.add((min(i, j), max(i, j)))
        return pairs
    cells = assignment.reshape(len(grid.ys), len(grid.xs)).tolist()
    for r, row in enumerate(cells):
        for c, robot in enumerate(row):
            for other in (
                row[c + 1] if c + 1 < len(row) else robot,
                cells[r + 1][c] if r + 1 < len(cells) else robot,
            ):
                if other != robot:
                    pairs.add((min(robot, other), max(robot, other)))
    return pairs


def plain_observation(
    sensors: np.ndarray,
    arena_size: float,
    shape: ObservationShape,
    eternal: np.ndarray,
    positions: np.ndarray,
    velocities: np.ndarray,
    assignment: np.ndarray,
    workloads: np.ndarray,
    readings: np.ndarray,
) -> dict[str, np.ndarray]:
    """Every robot's observation, one robot at a time (the components of the module table)."""
    n, k, cells = len(positions), shape.neighbours, shape.map_cells
    linked: list[set[int]] = [set() for _ in range(n)]
    pairs = {tuple(pair) for pair in eternal.tolist()}
    for i, j in pairs | plain_bordering(sensors, positions, assignment):
        if i != j:
            linked[i].add(j)
            linked[j].add(i)
    neighbours = np.zeros((n, k, 2))
    mask = np.zeros((n, k))
    neighbour_workloads = np.zeros((n, k))
    for i in range(n):
        heard = []
        for j in linked[i]:
            distance = float(np.sqrt(np.sum((positions[j] - positions[i]) ** 2)))
            if distance <= shape.comm_radius:
                heard.append((distance, j))
        for slot, (_, j) in enumerate(sorted(heard)[:k]):  # nearest, then lower index
            neighbours[i, slot] = positions[j] - positions[i]
            mask[i, slot] = 1.0
            neighbour_workloads[i, slot] = workloads[j]
    tree = cKDTree(sensors)
    offsets = (np.arange(cells) + 0.5) / cells * shape.map_side - shape.map_side / 2
    local_map = np.zeros((n, cells, cells))
    for i in range(n):
        for row in range(cells):
            for column in range(cells):
                point = positions[i] + np.array([offsets[column], offsets[row]])
                if np.all((point >= 0.0) & (point <= arena_size)):
                    local_map[i, row, column] = readings[tree.query(point)[1]]
    plain = {
        "position": positions,
        "velocity": velocities,
        "neighbours": neighbours,
        "neighbour_mask": mask,
        "workload": workloads,
        "neighbour_workloads": neighbour_workloads,
        "local_map": local_map,
    }
    return {name: value.astype(np.float32) for name, value in plain.items()}
