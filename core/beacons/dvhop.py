"""DV-Hop (eq. 9) and 3D-DV-Hop (eqs. 10, 11), on static and on virtual beacons.

1. Every anchor floods the network: each node keeps its minimum hop count to every anchor
   (:func:`.graph.hop_counts`).
2. Each anchor i computes its hop size from the other anchors it reaches,
   ``HopSize_i = sum_j |a_i - a_j| / sum_j f_ij`` (eq. 9 in 2D, eq. 10 in 3D — the same
   formula with one more coordinate), and floods it.
3. A node takes the hop size of its nearest anchor in hops (ties: the lowest anchor index,
   a deterministic stand-in for "the first packet heard"), estimates its distance to
   every anchor it reaches as hop size x hops, and multilaterates (eq. 11,
   :mod:`.multilateration`).

:func:`localize_from_anchors` is the shared engine of DV-Hop, MB-DV-Hop and TMB-DV-Hop:
the anchors may be static beacons or the broadcast points of mobile beacons.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import sparse
from scipy.spatial.distance import cdist

from ..progress import Cancelled, Progress, check, report, sub_progress
from .checks import BeaconInputError
from .graph import UNREACHABLE, hop_counts, hops_to_points
from .multilateration import DEFAULT_SOLVER, Solver, multilaterate_shared

_CHUNK = 2_000_000


@dataclass(frozen=True, eq=False)
class Localization:
    """What a localization algorithm produced.

    Attributes
    ----------
    estimates : ndarray, shape (N, dim)
        Position estimates of the static nodes (beacons: their own position); NaN rows for
        nodes left unlocalized.
    unreachable : ndarray of bool, shape (N,)
        Nodes with no path to any anchor.
    virtual_beacons : ndarray, shape (V, dim)
        Broadcast points of mobile beacons (empty for static-only algorithms).
    levels : ndarray of int, shape (N,), or None
        Hierarchy level at which each node was localized (-1: never).
    """

    estimates: np.ndarray
    unreachable: np.ndarray
    virtual_beacons: np.ndarray
    levels: np.ndarray | None = None


def hop_sizes(anchor_positions: np.ndarray, anchor_hops: np.ndarray) -> np.ndarray:
    """Each anchor's average distance per hop, eq. (9) / (10).

    Parameters
    ----------
    anchor_positions : ndarray, shape (A, dim)
    anchor_hops : ndarray of uint16, shape (A, A)
        Hop counts between anchors (:data:`UNREACHABLE` where no path).

    Returns
    -------
    ndarray, shape (A,)
        ``sum_j d_ij / sum_j f_ij`` over the other anchors j that anchor i reaches; NaN for
        an anchor that reaches no other.
    """
    h = np.asarray(anchor_hops)
    reach = (h != UNREACHABLE) & (h > 0)
    d = cdist(anchor_positions, anchor_positions)
    hops = np.where(reach, h, 0).astype(float)
    total_hops = hops.sum(1)
    with np.errstate(invalid="ignore", divide="ignore"):
        size = np.where(reach, d, 0.0).sum(1) / total_hops
    return np.where(total_hops > 0, size, np.nan)


def anchor_hops(hops: np.ndarray, anchor_vertices: np.ndarray,
                links: tuple[np.ndarray, np.ndarray] | None = None) -> np.ndarray:
    """Anchor-to-anchor hop counts, shape (A, A), 0 on the diagonal.

    Parameters
    ----------
    hops : ndarray of uint16, shape (A, N)
        Anchor-to-static-node hop counts.
    anchor_vertices : ndarray of int, shape (A,)
        Vertex of each anchor: < N for a static beacon, N + p for broadcast point p.
    links : (point_ids, node_ids), optional
        Broadcast links, needed when some anchors are broadcast points.
    """
    n = hops.shape[1]
    out = np.empty((hops.shape[0], anchor_vertices.size), dtype=np.uint16)
    static = anchor_vertices < n
    out[:, static] = hops[:, anchor_vertices[static]]
    if (~static).any():
        assert links is not None
        points = anchor_vertices[~static] - n
        to_points = hops_to_points(hops, links[0], links[1], int(points.max()) + 1)
        out[:, ~static] = to_points[:, points]
    np.fill_diagonal(out, 0)
    return out


def node_hop_sizes(hops: np.ndarray, sizes: np.ndarray,
                   groups: np.ndarray | None = None) -> np.ndarray:
    """The hop size each node uses.

    Parameters
    ----------
    hops : ndarray of uint16, shape (A, N)
        Anchor-to-node hop counts.
    sizes : ndarray, shape (A,)
        Anchor hop sizes (NaN: unusable).
    groups : ndarray of int, shape (A,), optional
        Anchor groups (which mobile beacon broadcast it). If given, a node averages the
        hop sizes of its nearest anchor in each group it reaches (TMB-DV-Hop's sharing);
        otherwise it takes its nearest anchor's.

    Returns
    -------
    ndarray, shape (N,)
        NaN for nodes that reach no anchor with a hop size.
    """
    usable = np.isfinite(sizes)
    if groups is None:
        groups = np.zeros(sizes.shape[0], dtype=np.int64)
    total = np.zeros(hops.shape[1])
    count = np.zeros(hops.shape[1])
    for g in np.unique(groups):
        sel = np.flatnonzero((groups == g) & usable)
        if sel.size == 0:
            continue
        h = hops if sel.size == hops.shape[0] else hops[sel]
        near = np.argmin(h, axis=0)
        ok = h[near, np.arange(h.shape[1])] != UNREACHABLE
        total += np.where(ok, sizes[sel][near], 0.0)
        count += ok
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(count > 0, total / count, np.nan)


def _reach_groups(hops: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Group nodes by the set of anchors they reach: (pattern per group, group per node)."""
    reach = hops != UNREACHABLE                       # (A, N)
    if reach.all():
        return np.ones((1, hops.shape[0]), bool), np.zeros(hops.shape[1], np.int64)
    packed = np.packbits(reach, axis=0).T             # (N, ceil(A/8))
    keys, inverse = np.unique(packed, axis=0, return_inverse=True)
    patterns = np.unpackbits(keys, axis=1, count=hops.shape[0]).astype(bool)
    return patterns, inverse.reshape(-1)


def multilaterate_from_hops(anchor_positions: np.ndarray, hops: np.ndarray,
                            node_sizes: np.ndarray, *, solver: Solver = DEFAULT_SOLVER,
                            distances: np.ndarray | None = None,
                            cancelled: Cancelled | None = None) -> np.ndarray:
    """Estimate nodes from hop size x hops to every anchor they reach (eq. 11).

    Nodes reaching the same anchors (one connected component) share one linear system.

    Parameters
    ----------
    anchor_positions : ndarray, shape (A, dim)
    hops : ndarray of uint16, shape (A, N)
    node_sizes : ndarray, shape (N,)
    distances : ndarray, shape (A, N), optional
        Distances to use instead of ``hops x node_sizes`` (Amorphous's smoothed hops).

    Returns
    -------
    ndarray, shape (N, dim)
        NaN rows for nodes with fewer than dim + 1 anchors, no hop size, or ill-conditioned
        anchors.
    """
    dim = anchor_positions.shape[1]
    n = hops.shape[1]
    out = np.full((n, dim), np.nan)
    patterns, group = _reach_groups(hops)
    for g, pattern in enumerate(patterns):
        sel = np.flatnonzero(pattern)
        nodes = np.flatnonzero((group == g) & np.isfinite(node_sizes))
        if sel.size < dim + 1 or nodes.size == 0:
            continue
        h = hops if sel.size == hops.shape[0] else hops[sel]
        step = max(1, _CHUNK // sel.size)
        for s in range(0, nodes.size, step):
            check(cancelled)
            chunk = nodes[s:s + step]
            if distances is None:
                dist = h[:, chunk].astype(float) * node_sizes[chunk]
            else:
                dist = distances[sel][:, chunk]
            out[chunk] = multilaterate_shared(anchor_positions[sel], dist,
                                              refine=solver.refine,
                                              min_degree=solver.min_degree,
                                              reference=solver.reference)
    return out


def localize_from_anchors(graph: sparse.csr_matrix, n_static: int,
                          anchor_positions: np.ndarray, anchor_vertices: np.ndarray, *,
                          groups: np.ndarray | None = None,
                          links: tuple[np.ndarray, np.ndarray] | None = None,
                          solver: Solver = DEFAULT_SOLVER,
                          progress: Progress | None = None,
                          cancelled: Cancelled | None = None) -> tuple[np.ndarray, np.ndarray]:
    """DV-Hop on any anchors: hop counts, hop sizes, per-node distances, multilateration.

    Parameters
    ----------
    graph : scipy.sparse.csr_matrix, shape (N + V, N + V)
        Static nodes first, then any broadcast points.
    n_static : int
        N.
    anchor_positions : ndarray, shape (A, dim)
    anchor_vertices : ndarray of int, shape (A,)
        Each anchor's vertex in ``graph``.
    groups : ndarray of int, shape (A,), optional
        See :func:`node_hop_sizes`.
    links : (point_ids, node_ids), optional
        Which static nodes hear each broadcast point (vertices N.. of ``graph``).

    Returns
    -------
    estimates : ndarray, shape (N, dim)
    hops : ndarray of uint16, shape (A, N)
    """
    hops_all = hop_counts(graph, anchor_vertices, progress=sub_progress(progress, 0, 0.8),
                          cancelled=cancelled)
    hops = hops_all[:, :n_static] if hops_all.shape[1] != n_static else hops_all
    del hops_all
    sizes = hop_sizes(anchor_positions, anchor_hops(hops, anchor_vertices, links))
    report(progress, 0.8, "hop sizes")
    node_sizes = node_hop_sizes(hops, sizes, groups)
    report(progress, 0.85, "multilateration")
    est = multilaterate_from_hops(anchor_positions, hops, node_sizes, solver=solver,
                                  cancelled=cancelled)
    report(progress, 1.0, "localized")
    return est, hops


def require_anchors(count: int, dim: int, what: str) -> None:
    """Refuse an algorithm run with fewer than dim + 1 anchors."""
    if count < dim + 1:
        raise BeaconInputError(f"{what}: {count} beacon(s) but multilateration in {dim}D "
                               f"needs at least {dim + 1}; add beacons")


def dv_hop(network, *, solver: Solver = DEFAULT_SOLVER, progress: Progress | None = None,
           cancelled: Cancelled | None = None) -> Localization:
    """DV-Hop (2D, eq. 9) or 3D-DV-Hop (eqs. 10, 11) with the static beacons.

    Parameters
    ----------
    network : Network
    solver : Solver
        Multilateration options.

    Returns
    -------
    Localization
    """
    beacons = network.beacon_ids
    require_anchors(beacons.size, network.dim, "dv-hop")
    pos = network.positions
    est, hops = localize_from_anchors(network.adjacency, pos.shape[0], pos[beacons], beacons,
                                      solver=solver, progress=progress, cancelled=cancelled)
    est[beacons] = pos[beacons]
    unreachable = hops.min(axis=0) == UNREACHABLE
    return Localization(est, unreachable, np.empty((0, network.dim)))
