"""Which robots interact in the safety QP this tick: pairs within reach, and groups of robots
joined by the collision rows that bind.

Plain numpy and scipy: neither mujoco nor mink is imported here.

Why groups may be solved apart (the argument of
:class:`~masnet_mj.safety.closed_form.SeparableStep`, one level up): split the robots into
groups and drop every collision row between two groups. What is left is one QP per group, each
over its own dofs, and the sum of their optima is the optimum of that relaxation. If it also
meets every dropped row, it is feasible for the whole-scene QP and optimal for a relaxation of
it, hence the whole-scene QP's unique optimum (the objective is strictly convex). Otherwise the
groups of a dropped row that does not hold are merged and solved again; groups only grow, along
pairs within reach, so this ends, at worst with the connected groups of pairs within reach.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree


def pairs_within(positions: np.ndarray, reach: float) -> np.ndarray:
    """Index pairs (i < j) of robots whose centres are at most ``reach`` apart.

    Args:
        positions: Robot positions. Shape (n, 2) [m].
        reach: Centre distance [m].

    Returns:
        Pairs sorted by (i, j). Shape (m, 2) int.
    """
    if len(positions) < 2:
        return np.zeros((0, 2), dtype=np.intp)
    pairs = cKDTree(positions).query_pairs(reach, output_type="ndarray").astype(np.intp)
    order = np.lexsort((pairs[:, 1], pairs[:, 0]))
    return pairs[order].reshape(-1, 2)


def merge_groups(labels: np.ndarray, joined: np.ndarray) -> np.ndarray:
    """The groups after merging the two groups of every joined pair.

    Args:
        labels: Group label per robot, in [0, n). Shape (n,) int.
        joined: Robot index pairs whose groups merge. Shape (m, 2) int.

    Returns:
        New labels, one per connected set of old groups, numbered in order of each set's
        smallest old label. Shape (n,) int.
    """
    if not len(joined):
        return labels
    a, b = labels[joined[:, 0]], labels[joined[:, 1]]
    # Connected components of the labels by hooking and pointer jumping (numpy only: a
    # scipy.sparse graph and csgraph cost ~0.1 ms a call in overhead, several calls a tick).
    # root[v] <= v always, and only ever decreases; each round hooks every edge's larger root
    # under the smaller, then compresses every chain to its root. At the fixed point both
    # ends of every edge have one root, the smallest label of their set.
    root = np.arange(len(labels))
    while True:
        root_a, root_b = root[a], root[b]
        hooked = root.copy()
        smaller = np.minimum(root_a, root_b)
        np.minimum.at(hooked, root_a, smaller)
        np.minimum.at(hooked, root_b, smaller)
        while True:  # ends: every step lowers a parent pointer, which points lower
            jumped = hooked[hooked]
            if np.array_equal(jumped, hooked):
                break
            hooked = jumped
        if np.array_equal(hooked, root):
            break
        root = hooked
    # Numbered in order of each set's root, its smallest label (as csgraph numbers them).
    _, component = np.unique(root, return_inverse=True)
    return component[labels]


def members_by_group(labels: np.ndarray, groups: np.ndarray) -> list[np.ndarray]:
    """The robots of each of ``groups``, each sorted by index.

    Args:
        labels: Group label per robot. Shape (n,) int.
        groups: The labels asked for. Shape (g,) int.
    """
    order = np.argsort(labels, kind="stable")
    sorted_labels = labels[order]
    start = np.searchsorted(sorted_labels, groups, side="left")
    stop = np.searchsorted(sorted_labels, groups, side="right")
    return [order[i:j] for i, j in zip(start, stop, strict=True)]


def pairs_by_group(labels: np.ndarray, pairs: np.ndarray, groups: np.ndarray) -> list[np.ndarray]:
    """The indices into ``pairs`` of the pairs inside each of ``groups`` (both robots in it),
    in their order in ``pairs``; each shape (k,) int.

    Args:
        labels: Group label per robot. Shape (n,) int.
        pairs: Robot index pairs. Shape (m, 2) int.
        groups: The labels asked for. Shape (g,) int.
    """
    label = labels[pairs[:, 0]]
    inside = np.flatnonzero(label == labels[pairs[:, 1]])
    order = inside[np.argsort(label[inside], kind="stable")]
    sorted_labels = label[order]
    start = np.searchsorted(sorted_labels, groups, side="left")
    stop = np.searchsorted(sorted_labels, groups, side="right")
    return [order[i:j] for i, j in zip(start, stop, strict=True)]


class PairMemory:
    """The pairs that shaped the groups of the last ticks, to start the next tick from.

    Any partition is a valid start (module docstring), so what is remembered changes only how
    many rounds of merging a tick takes and how large its groups are, never its answer. Each
    pair is remembered for a number of ticks given when it is seen (:meth:`remember`).

    Args:
        n: Robots.
    """

    def __init__(self, n: int) -> None:
        self.n = n
        self._keys = np.zeros(0, dtype=np.int64)  # i n + j per pair, sorted
        self._until = np.zeros(0, dtype=np.int64)  # the last tick it is remembered for
        self._now = 0

    def pairs(self) -> np.ndarray:
        """The pairs remembered for this tick. Shape (m, 2) int."""
        return np.stack(np.divmod(self._keys, self.n), axis=1).astype(np.intp)

    def remember(self, pairs: np.ndarray, ticks: np.ndarray) -> None:
        """End a tick: remember each of ``pairs`` (shape (m, 2) int) for the next ``ticks``
        ticks (shape (m,) int, at least 1), or longer if it already was."""
        keys = pairs[:, 0].astype(np.int64) * self.n + pairs[:, 1]
        keys = np.concatenate([self._keys, keys])
        until = np.concatenate([self._until, self._now + np.asarray(ticks, dtype=np.int64)])
        order = np.lexsort((-until, keys))  # by key, the longest memory first
        keys, until = keys[order], until[order]
        first = np.ones(len(keys), dtype=bool)
        first[1:] = keys[1:] != keys[:-1]
        self._now += 1
        kept = first & (until >= self._now)
        self._keys, self._until = keys[kept], until[kept]
