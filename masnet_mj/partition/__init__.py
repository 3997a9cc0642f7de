"""Discrete Voronoi partition of the sensors (eq. 3), cell masses (eq. 4) and centroids (eq. 7).

Each sensor reports to its nearest robot; the groups of sensors are the discrete Voronoi cells.
No cell boundary is ever computed (paper section 2.2). Plain numpy and scipy.

Two ways in:

- :func:`partition` (``cells``) is stateless: it assigns every sensor afresh.
- :class:`PartitionTracker` (``tracker``) exploits what the simulation knows: fixed sensors,
  robots that move a little per tick, often static readings. It re-decides only the sensors
  whose certificate ran out, and its assignment equals the brute-force rule exactly.

Both assign by the kernels of ``nearest``, which equal :func:`nearest_robot_brute_force`.
"""

from masnet_mj.partition.cells import Partition, centroids_from_moments, partition
from masnet_mj.partition.nearest import nearest_robot, nearest_robot_brute_force
from masnet_mj.partition.tracker import PartitionTracker

__all__ = [
    "Partition",
    "PartitionTracker",
    "centroids_from_moments",
    "nearest_robot",
    "nearest_robot_brute_force",
    "partition",
]
