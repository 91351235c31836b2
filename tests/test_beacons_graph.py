"""Networks, radio links and hop counts, checked against brute force and networkx."""

import networkx as nx
import numpy as np
import pytest
from scipy import sparse

from courtside.core.beacons import make_network
from courtside.core.beacons.graph import (
    UNREACHABLE,
    hop_counts,
    hops_to_points,
    links_to_points,
    with_points,
)
from courtside.core.beacons.radio import Radio
from courtside.core.beacons.region import Region


def _nx_graph(adj) -> nx.Graph:
    g = nx.Graph()
    g.add_nodes_from(range(adj.shape[0]))
    coo = adj.tocoo()
    g.add_edges_from(zip(coo.row.tolist(), coo.col.tolist(), strict=True))
    return g


@pytest.mark.parametrize("radio", [Radio(), Radio("quasi-unit-disk", alpha=0.6, p_link=0.4),
                                   Radio("doi", doi=0.02)])
@pytest.mark.parametrize("dim", [2, 3])
def test_hop_counts_match_networkx_bfs(radio, dim):
    net = make_network(dim=dim, nodes=150, beacons=12, radius=22 if dim == 2 else 35,
                       seed=4, radio=radio)
    hops = hop_counts(net.adjacency, net.beacon_ids)
    assert hops.dtype == np.uint16
    g = _nx_graph(net.adjacency)
    for k, b in enumerate(net.beacon_ids):
        want = np.full(150, UNREACHABLE, dtype=np.uint16)
        for v, h in nx.single_source_shortest_path_length(g, int(b)).items():
            want[v] = h
        np.testing.assert_array_equal(hops[k], want)


def test_unit_disk_links_are_exactly_the_pairs_within_range():
    net = make_network(nodes=120, beacons=5, radius=18, seed=2)
    p = net.positions
    d = np.linalg.norm(p[:, None] - p[None], axis=-1)
    want = (d <= 18) & ~np.eye(120, dtype=bool)
    np.testing.assert_array_equal(net.adjacency.toarray() > 0, want)


def test_quasi_unit_disk_keeps_its_sure_and_impossible_ranges():
    net = make_network(nodes=300, beacons=5, radius=20, seed=3,
                       radio=Radio("quasi-unit-disk", alpha=0.5, p_link=0.5))
    p = net.positions
    d = np.linalg.norm(p[:, None] - p[None], axis=-1)
    linked = net.adjacency.toarray() > 0
    off = ~np.eye(300, dtype=bool)
    assert linked[(d <= 10) & off].all()
    assert not linked[d > 20].any()
    grey = (d > 10) & (d <= 20)
    assert 0.4 < linked[grey].mean() < 0.6
    np.testing.assert_array_equal(linked, linked.T)


def test_doi_ranges_vary_with_direction_but_links_stay_symmetric():
    net = make_network(nodes=300, beacons=5, radius=20, seed=3, radio=Radio("doi", doi=0.05))
    k = net.patterns
    assert k.shape == (300, 360) and k.std() > 0.02
    assert np.abs(k[:, 0] - k[:, -1]).max() < 0.2  # the loop closes smoothly
    linked = net.adjacency.toarray() > 0
    np.testing.assert_array_equal(linked, linked.T)
    d = np.linalg.norm(net.positions[:, None] - net.positions[None], axis=-1)
    assert not linked[d > 20 * k.max()].any()
    unit = d <= 20
    assert (linked != unit).sum() > 0     # irregularity changes some links


def test_broadcast_points_are_sources_never_relays():
    """A virtual beacon floods the network but cannot carry hops between nodes."""
    pos = np.array([[0.0, 0], [30, 0], [60, 0]])
    net_adj = sparse.csr_matrix((3, 3))                 # three isolated nodes
    point = np.array([[15.0, 0]])          # hears nodes 0 and 1 (R = 16)
    p, q = links_to_points(pos, point, 16.0, Radio(), None, np.random.default_rng(0))
    assert q.tolist() == [0, 1]
    g = with_points(net_adj, p, q, 1)
    hops = hop_counts(g, np.array([0, 3]))
    assert hops[0].tolist() == [0, UNREACHABLE, UNREACHABLE, UNREACHABLE]
    assert hops[1].tolist() == [1, 1, UNREACHABLE, 0]
    to_pt = hops_to_points(hops[:, :3], p, q, 1)
    assert to_pt[:, 0].tolist() == [1, 2]   # via node 0 then the point; itself: 1 + 1


def test_hops_to_points_agree_with_networkx():
    net = make_network(nodes=80, beacons=6, radius=25, seed=9)
    pts = np.random.default_rng(1).uniform(0, 100, (10, 2))
    p, q = links_to_points(net.positions, pts, 25, Radio(), None, np.random.default_rng(0))
    hops = hop_counts(net.adjacency, net.beacon_ids)
    got = hops_to_points(hops, p, q, 10)
    g = _nx_graph(net.adjacency)
    for v in range(10):
        g.add_edges_from((f"p{v}", int(u)) for u in q[p == v])
    for k, b in enumerate(net.beacon_ids):
        lengths = nx.single_source_shortest_path_length(g, int(b))
        for v in range(10):
            # networkx may relay through other points; with none on the path it agrees
            want = lengths.get(f"p{v}", UNREACHABLE)
            assert got[k, v] >= want
            if got[k, v] != UNREACHABLE:
                assert got[k, v] == 1 + min(hops[k, u] for u in q[p == v])


@pytest.mark.parametrize("kind", ["square", "c", "o"])
@pytest.mark.parametrize("deployment", ["uniform", "grid"])
def test_deployment_stays_in_its_region(kind, deployment):
    net = make_network(region=kind, nodes=400, beacons=10, radius=15, seed=5,
                       deployment=deployment)
    assert net.positions.shape == (400, 2)
    assert Region(kind, 2, 100.0).contains(net.positions).all()
    assert net.is_beacon.sum() == 10


def test_grid_deployment_is_regular():
    net = make_network(nodes=100, beacons=10, radius=15, seed=5, deployment="grid",
                       jitter=0.0)
    xs = np.unique(np.round(net.positions[:, 0], 6))
    assert len(xs) == 10 and np.allclose(np.diff(xs), 10.0)


def test_same_seed_same_network_other_seed_other_network():
    a = make_network(nodes=100, beacons=10, radius=20, seed=7)
    b = make_network(nodes=100, beacons=10, radius=20, seed=7)
    c = make_network(nodes=100, beacons=10, radius=20, seed=8)
    np.testing.assert_array_equal(a.positions, b.positions)
    np.testing.assert_array_equal(a.is_beacon, b.is_beacon)
    assert (a.adjacency != b.adjacency).nnz == 0
    assert not np.array_equal(a.positions, c.positions)
