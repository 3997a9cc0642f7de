"""Labels of the robots and sources, as the recording names them.

Stand-in for ``masnet_mj.naming`` (``robot_name``, ``source_name``), which is to replace it.
"""

from __future__ import annotations


def robot_name(i: int) -> str:
    """Label of robot i: ``robot_00``."""
    return f"robot_{i:02d}"


def source_name(j: int) -> str:
    """Label of source j: ``source_00``."""
    return f"source_{j:02d}"
