"""The arena and the robot hull: the geometry that scenario values are checked against."""

from __future__ import annotations

from masnet_mj.model_files import physics

#: Default side of the square arena V = (0, size)^2 [m] (``arena.size``): the paper's unit
#: square.
ARENA_SIZE = 1.0
#: Hull radius of a robot [m], read from ``models/robot.xml``.
ROBOT_RADIUS = physics().hull_radius

#: A point of the plane (x, y) [m].
Vec2 = tuple[float, float]


def hull_region(box: tuple[Vec2, Vec2], size: float = ARENA_SIZE) -> tuple[Vec2, Vec2]:
    """``box`` shrunk so that a hull centred in it lies inside the arena.

    Args:
        box: ``((xmin, ymin), (xmax, ymax))`` [m].
        size: Side of the arena [m].

    Returns:
        The shrunk box, same layout [m]; empty (min >= max) if no hull fits.
    """
    (x0, y0), (x1, y1) = box
    lo, hi = ROBOT_RADIUS, size - ROBOT_RADIUS
    return (max(x0, lo), max(y0, lo)), (min(x1, hi), min(y1, hi))


def in_arena(point: Vec2, size: float = ARENA_SIZE) -> bool:
    """Whether ``point`` [m] lies in the closed arena [0, size]^2."""
    return all(0.0 <= v <= size for v in point)


def hull_in_arena(point: Vec2, size: float = ARENA_SIZE) -> bool:
    """Whether a hull centred at ``point`` [m] lies inside the arena of side ``size`` [m]
    (touching allowed)."""
    lo, hi = ROBOT_RADIUS, size - ROBOT_RADIUS
    return all(lo <= v <= hi for v in point)
