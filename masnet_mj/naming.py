"""Names of the robots and source markers, shared by the MuJoCo scene and the recording.

Plain Python: the one place that spells ``robot_00`` and ``source_00``. In the scene each robot
is a copy of ``models/robot.xml`` and each source a copy of ``models/source.xml``, attached
with the prefix given here (``robot_00/base``, ``robot_00/slide_x``, ``source_00/marker``).
"""

from __future__ import annotations


def robot_name(i: int) -> str:
    """Name of robot i: ``robot_00``, ``robot_01``, ..."""
    return f"robot_{i:02d}"


def robot_prefix(i: int) -> str:
    """Prefix of robot i's elements in the scene: ``robot_00/``."""
    return f"{robot_name(i)}/"


def source_name(j: int) -> str:
    """Name of pollution source j: ``source_00``, ``source_01``, ..."""
    return f"source_{j:02d}"


def source_prefix(j: int) -> str:
    """Prefix of source j's marker elements in the scene: ``source_00/``."""
    return f"{source_name(j)}/"
