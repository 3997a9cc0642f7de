import networkx as nx
import numpy as np

from masnet_mj.graph import adjacency, eternal_links


def test_ba_graph_is_connected_with_expected_edge_count():
    for seed in range(5):
        links = eternal_links(12, "ba", 1, seed)
        g = nx.Graph([tuple(e) for e in links])
        assert nx.is_connected(g) and g.number_of_nodes() == 12
        assert len(links) == 3 + 9 * 1  # the 3-node seed triangle plus m links per new node
        assert np.all(links[:, 0] < links[:, 1])


def test_ba_graph_is_reproducible_per_seed():
    np.testing.assert_array_equal(eternal_links(12, "ba", 2, 3), eternal_links(12, "ba", 2, 3))
    assert not np.array_equal(eternal_links(12, "ba", 1, 0), eternal_links(12, "ba", 1, 1))


def test_complete_graph():
    assert len(eternal_links(12, "complete")) == 66


def test_adjacency_is_symmetric_with_self_loops():
    a = adjacency(4, np.array([[0, 1]]), np.array([[2, 3], [1, 2]]))
    assert np.array_equal(a, a.T)
    assert np.all(np.diag(a))
    assert a.sum() == 4 + 2 * 3
