"""Every scene size at which an accelerator takes over from a reference path, named, in one place.

Each concern with a fast path has one reference implementation of its math, which the tests
compare the accelerator against (the parity tests named below). Which one runs is decided by
the scene's size alone, from these thresholds; none changes an answer beyond the tolerance its
parity test states, only the time taken. The timings behind each value are in docs/swarm.md and
docs/performance.md (the shared 2-core benchmark machine).

Thresholds of a loop's inner arithmetic (how many sensors make a bincount beat ufunc.at, and
the like) stay beside that loop: they choose between two spellings of one computation, not
between two algorithms.

Imports nothing.
"""

#: Nearest robot per sensor (:mod:`~masnet_mj.partition.nearest`, and the power diagram's
#: :mod:`~masnet_mj.partition.power`): up to this many robots one broadcast pass over every
#: robot (the reference), above it a KD-tree query with ties re-decided by the broadcast rule.
#: The two cross between 30 and 100 robots. Parity: tests/test_partition_nearest.py.
BRUTE_FORCE_MAX_ROBOTS = 32

#: Partition regions (:mod:`~masnet_mj.partition.regions`): up to this many robots the two
#: largest steps come from sorting a Python list, which beats a numpy partition's call overhead.
FEW_ROBOTS = 64

#: Voronoi neighbours (:mod:`~masnet_mj.voronoi`): above this many generators the pairs come
#: from the generators' own diagram with its ridges clipped to the square (n points instead of
#: the mirror construction's 5n). Parity: tests/test_voronoi.py.
PLAIN_DIAGRAM_ABOVE = 50

#: Closest pair of robots (:func:`~masnet_mj.metrics.min_pair_distance`): above this many robots
#: a KD-tree instead of all n (n - 1) / 2 pairs. Parity: tests/test_metrics.py.
PAIRWISE_MAX_ROBOTS = 256

#: Safety layer (:func:`~masnet_mj.safety.solver.choose`): above this many
#: robots one QP per group of interacting robots instead of mink's whole-scene QP (the
#: reference). Parity: tests/test_safety_groups.py.
GROUPED_SAFETY_ABOVE = 50

#: A group's QP (:mod:`~masnet_mj.safety.group_qp`): groups of more robots go to the sparse
#: solver (:mod:`~masnet_mj.safety.sparse_qp`), the rest to daqp's dense active set (faster up
#: to ~30 robots; kept to 50 so that groups of up to 50 get exactly what mink's daqp-solved QP
#: gives). Parity: tests/test_group_qp.py, tests/test_sparse_qp.py.
SPARSE_GROUP_ABOVE = 50

#: The sparse solver's active-set polish (:mod:`~masnet_mj.safety.sparse_qp`): groups of at
#: most this many dofs are polished with dense arrays (at 200 dofs 0.13-0.4 ms a round against
#: SuperLU's 0.6; equal near 280; above ~300 the dense products go to OpenBLAS's threads and
#: take 8-16 ms on the 2-core machine). Parity: tests/test_sparse_qp.py.
DENSE_POLISH_DOFS = 240
