"""DV-Hop's hop sizes (eqs. 9, 10) and multilateration (eq. 11) on hand-made cases."""

import numpy as np
import pytest
from scipy import sparse

from courtside.core.beacons import RunSpec, make_network, run
from courtside.core.beacons.dvhop import dv_hop, hop_sizes, localize_from_anchors, node_hop_sizes
from courtside.core.beacons.graph import UNREACHABLE
from courtside.core.beacons.multilateration import (
    Solver,
    coplanarity_degree,
    multilaterate_sets,
    multilaterate_shared,
)


def _chain(n: int) -> sparse.csr_matrix:
    i = np.arange(n - 1)
    m = sparse.csr_matrix((np.ones(2 * (n - 1)), (np.r_[i, i + 1], np.r_[i + 1, i])),
                          shape=(n, n))
    m.sort_indices()
    return m


def test_hop_size_is_sum_of_distances_over_sum_of_hops():
    # Beacons A(0,0), B(30,0), C(30,40); hops AB=2, AC=5, BC=3 (eq. 9, i != j).
    pos = np.array([[0.0, 0], [30, 0], [30, 40]])
    hops = np.array([[0, 2, 5], [2, 0, 3], [5, 3, 0]], dtype=np.uint16)
    np.testing.assert_allclose(hop_sizes(pos, hops), [(30 + 50) / 7, (30 + 40) / 5,
                                                      (50 + 40) / 8])


def test_3d_hop_size_uses_the_third_coordinate_and_skips_unreachable_beacons():
    pos = np.array([[0.0, 0, 0], [0, 0, 12], [5, 5, 5]])
    hops = np.array([[0, 3, UNREACHABLE], [3, 0, UNREACHABLE], [UNREACHABLE] * 2 + [0]],
                    dtype=np.uint16)
    size = hop_sizes(pos, hops)
    np.testing.assert_allclose(size[:2], [4.0, 4.0])
    assert np.isnan(size[2])             # reaches no other beacon: no hop size


def test_a_node_takes_the_hop_size_of_its_nearest_beacon_in_hops():
    hops = np.array([[1, 4, UNREACHABLE], [3, 2, UNREACHABLE]], dtype=np.uint16)
    got = node_hop_sizes(hops, np.array([10.0, 20.0]))
    assert got[0] == 10.0 and got[1] == 20.0 and np.isnan(got[2])


def test_a_straight_chain_gives_exact_hop_sizes_but_cannot_be_localized():
    """Nodes every 10 m on a line: hop size is exactly 10; the beacons are collinear."""
    n = 9
    pos = np.column_stack([np.arange(n) * 10.0, np.zeros(n)])
    beacons = np.array([0, 8])
    est, hops = localize_from_anchors(_chain(n), n, pos[beacons], beacons)
    assert hops[0].tolist() == list(range(n))
    np.testing.assert_allclose(hop_sizes(pos[beacons], hops[:, beacons]), [10.0, 10.0])
    # two collinear anchors cannot localize in 2D: every node is left unlocalized
    assert np.isnan(est).all()


@pytest.mark.parametrize("reference", ["mean", "last"])
@pytest.mark.parametrize("dim", [2, 3])
def test_multilateration_is_exact_on_noise_free_distances(dim, reference):
    rng = np.random.default_rng(0)
    anchors = rng.uniform(0, 100, (7, dim))
    truth = rng.uniform(0, 100, (50, dim))
    dist = np.linalg.norm(anchors[:, None] - truth[None], axis=-1)      # (K, M)
    np.testing.assert_allclose(multilaterate_shared(anchors, dist, reference=reference),
                               truth, atol=1e-8)
    sets = np.broadcast_to(anchors, (50, 7, dim))
    np.testing.assert_allclose(multilaterate_sets(sets, dist.T, reference=reference),
                               truth, atol=1e-8)


def test_gauss_newton_reduces_the_range_residual():
    rng = np.random.default_rng(1)
    anchors = rng.uniform(0, 100, (8, 2))
    truth = rng.uniform(20, 80, (200, 2))
    dist = np.linalg.norm(anchors[:, None] - truth[None], axis=-1) \
        * rng.uniform(0.8, 1.2, (8, 200))

    def residual(x):
        return np.mean((np.linalg.norm(anchors[:, None] - x[None], axis=-1) - dist) ** 2)

    lin = multilaterate_shared(anchors, dist)
    gn = multilaterate_shared(anchors, dist, refine=True)
    assert residual(gn) < residual(lin)


def test_collinear_or_coplanar_anchors_leave_the_node_unlocalized():
    line = np.column_stack([np.linspace(0, 90, 6), np.linspace(0, 45, 6)])
    truth = np.array([[40.0, 60.0]])
    dist = np.linalg.norm(line[:, None] - truth[None], axis=-1) + 1.0
    assert np.isnan(multilaterate_shared(line, dist)).all()
    plane = np.random.default_rng(2).uniform(0, 50, (8, 3))
    plane[:, 2] = 10.0 + 1e-9 * np.arange(8)
    d3 = np.linalg.norm(plane - [20, 20, 30], axis=1)[None]
    assert np.isnan(multilaterate_sets(plane[None], d3)).all()
    assert coplanarity_degree(line) < 1e-12 and coplanarity_degree(plane) < 1e-6


def test_coplanarity_degree_is_one_for_an_isotropic_set():
    square = np.array([[0.0, 0], [1, 0], [1, 1], [0, 1]])
    assert coplanarity_degree(square) == pytest.approx(1.0)
    tetra = np.array([[1.0, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1]])
    assert coplanarity_degree(tetra) == pytest.approx(1.0)
    assert coplanarity_degree(tetra[:3]) == 0.0       # too few anchors for 3D


def test_dv_hop_localizes_a_dense_grid_well():
    net = make_network(nodes=225, beacons=25, radius=15, seed=3, deployment="grid",
                       jitter=0.2)
    loc = dv_hop(net)
    unknown = ~net.is_beacon
    err = np.linalg.norm(loc.estimates[unknown] - net.positions[unknown], axis=1) / 15
    assert np.isfinite(err).all() and err.mean() < 0.35


def test_a_disconnected_network_reports_its_unreachable_nodes():
    # radius 6 m in a 100 m square with 60 nodes: many isolated nodes
    r = run(RunSpec("dv-hop", 60, 20, 6, seed=2))
    unreachable = np.flatnonzero(r.unreachable & r.unknown)
    assert unreachable.size > 0
    assert np.isnan(r.estimates[unreachable]).all()
    assert r.unlocalized >= unreachable.size and r.coverage < 1
    doc = r.to_document()
    assert doc["unreachable"] == unreachable.tolist()
    assert doc["unlocalized"] == sum(n["estimate"] is None for n in doc["nodes"])


@pytest.mark.parametrize("reference", ["mean", "last"])
def test_dv_hop_matches_a_brute_force_networkx_implementation(reference):
    nx = pytest.importorskip("networkx")
    net = make_network(nodes=150, beacons=15, radius=20, seed=6)
    pos, beacons = net.positions, net.beacon_ids
    g = nx.Graph()
    g.add_nodes_from(range(150))
    g.add_edges_from((i, j) for i in range(150) for j in range(i + 1, 150)
                     if np.linalg.norm(pos[i] - pos[j]) <= 20)
    hops = [nx.single_source_shortest_path_length(g, int(b)) for b in beacons]
    size = []
    for i, bi in enumerate(beacons):
        others = [j for j, bj in enumerate(beacons) if j != i and int(bj) in hops[i]]
        size.append(sum(np.linalg.norm(pos[bi] - pos[beacons[j]]) for j in others)
                    / sum(hops[i][int(beacons[j])] for j in others) if others else np.nan)
    got = dv_hop(net, solver=Solver(reference=reference)).estimates
    for v in np.flatnonzero(~net.is_beacon):
        reach = [i for i in range(len(beacons)) if int(v) in hops[i]]
        if len(reach) < 3:
            assert np.isnan(got[v]).all()
            continue
        near = min(reach, key=lambda i: (hops[i][int(v)], i))
        a = pos[beacons[reach]]
        d = np.array([size[near] * hops[i][int(v)] for i in reach])
        c, cd2, ca2 = (a.mean(0), np.mean(d * d), np.mean((a * a).sum(1))) \
            if reference == "mean" else (a[-1], d[-1] ** 2, (a[-1] ** 2).sum())
        want = np.linalg.lstsq(-2 * (a - c), d * d - cd2 - (a * a).sum(1) + ca2,
                               rcond=None)[0]
        np.testing.assert_allclose(got[v], want, atol=1e-7)
