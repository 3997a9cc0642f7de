"""The robots' communication graph (paper section 3): eternal links plus temporary
Voronoi-neighbour links. Plain numpy and networkx.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import networkx as nx
import numpy as np

if TYPE_CHECKING:
    from masnet_mj.scenario import Scenario


def scenario_links(scenario: Scenario) -> np.ndarray:
    """The scenario's eternal links (``policy.graph``, ``policy.ba_edges``,
    ``policy.graph_seed``), held for the whole task. Shape (e, 2) int."""
    p = scenario.policy
    seed = scenario.resolved_seed(p.graph_seed)
    return eternal_links(scenario.robots.count, p.graph, p.ba_edges, seed)


def eternal_links(n: int, kind: str, edges_per_node: int = 1, seed: int = 0) -> np.ndarray:
    """The links held for the whole run.

    Args:
        n: Number of robots.
        kind: ``"ba"``: a Barabasi-Albert graph grown from a complete graph of 3 nodes, as in
            the paper's Fig. 8; ``"complete"``: every pair (the paper's oscillation remark).
        edges_per_node: The BA model's m, links each new node makes.
        seed: Seed of the BA growth.

    Returns:
        Index pairs (i < j), sorted. Shape (p, 2) int.
    """
    if kind == "complete":
        graph = nx.complete_graph(n)
    elif kind == "ba":
        graph = nx.barabasi_albert_graph(
            n, edges_per_node, seed=seed, initial_graph=nx.complete_graph(3)
        )
    else:
        raise ValueError(f"unknown graph kind {kind!r}")
    pairs = np.array(sorted(tuple(sorted(e)) for e in graph.edges()), dtype=np.intp)
    return pairs.reshape(-1, 2)


def adjacency(n: int, *pair_sets: np.ndarray) -> np.ndarray:
    """Adjacency A with a_ii = 1 (a robot is its own neighbour, paper section 3).

    Args:
        n: Number of robots.
        pair_sets: Arrays of index pairs, each shape (p, 2) int.

    Returns:
        Symmetric boolean matrix. Shape (n, n).
    """
    a = np.eye(n, dtype=bool)
    for pairs in pair_sets:
        if len(pairs):
            a[pairs[:, 0], pairs[:, 1]] = True
            a[pairs[:, 1], pairs[:, 0]] = True
    return a
