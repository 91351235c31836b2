"""Connectivity graph and hop counts.

Links come from a KD-tree (:class:`scipy.spatial.cKDTree`): ``query_pairs`` lists the
candidate pairs within the longest possible link, so memory grows with the number of
links, never with N^2. Hop counts are breadth-first searches from the anchors only
(:func:`scipy.sparse.csgraph.breadth_first_order`), stored as uint16 with
:data:`UNREACHABLE` for "no path".
"""

from __future__ import annotations

import numpy as np
from scipy import sparse
from scipy.sparse import csgraph
from scipy.spatial import cKDTree

from ..progress import Cancelled, Progress, check, report
from .checks import BeaconInputError
from .radio import Radio

UNREACHABLE = np.iinfo(np.uint16).max


def _csr(i: np.ndarray, j: np.ndarray, n: int) -> sparse.csr_matrix:
    """Symmetric 0/1 CSR matrix from undirected pairs, float64 with sorted indices."""
    rows = np.concatenate([i, j])
    cols = np.concatenate([j, i])
    m = sparse.csr_matrix((np.ones(rows.size), (rows, cols)), shape=(n, n))
    m.sum_duplicates()
    m.data[:] = 1.0
    m.sort_indices()
    return m


def build_adjacency(positions: np.ndarray, radius: float, radio: Radio,
                    rng: np.random.Generator) -> tuple[sparse.csr_matrix, np.ndarray | None]:
    """Link the nodes.

    Parameters
    ----------
    positions : ndarray, shape (N, dim)
    radius : float
        Nominal range R, metres.
    radio : Radio
    rng : numpy.random.Generator
        DOI patterns, then quasi-unit-disk draws.

    Returns
    -------
    adjacency : scipy.sparse.csr_matrix, shape (N, N)
    patterns : ndarray, shape (N, 360), or None
    """
    n = positions.shape[0]
    patterns = radio.patterns(n, rng)
    pairs = cKDTree(positions).query_pairs(radio.reach(radius, patterns),
                                           output_type="ndarray")
    pairs = pairs[np.lexsort((pairs[:, 1], pairs[:, 0]))]  # a fixed order for the draws
    i, j = pairs[:, 0], pairs[:, 1]
    vec = positions[j] - positions[i]
    d = np.linalg.norm(vec, axis=1)
    keep = radio.keep(d, radius, rng, vectors=vec,
                      pattern_a=None if patterns is None else patterns[i],
                      pattern_b=None if patterns is None else patterns[j])
    return _csr(i[keep], j[keep], n), patterns


def links_to_points(positions: np.ndarray, points: np.ndarray, radius: float, radio: Radio,
                    patterns: np.ndarray | None,
                    rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Which static nodes hear each broadcast point (a virtual beacon).

    Uses ``cKDTree.sparse_distance_matrix`` between the two trees. The mobile beacon's
    antenna is isotropic; a DOI node still needs to reach the point back.

    Parameters
    ----------
    positions : ndarray, shape (N, dim)
    points : ndarray, shape (V, dim)

    Returns
    -------
    point_ids, node_ids : ndarray of int64, shape (L,)
        Linked (point, node) pairs, sorted by point then node.
    """
    if len(points) == 0:
        return np.empty(0, np.int64), np.empty(0, np.int64)
    reach = radio.reach(radius, patterns)
    rec = cKDTree(points).sparse_distance_matrix(cKDTree(positions), reach,
                                                 output_type="ndarray")
    order = np.lexsort((rec["j"], rec["i"]))
    p, q, d = rec["i"][order].astype(np.int64), rec["j"][order].astype(np.int64), \
        rec["v"][order]
    vec = points[p] - positions[q]
    keep = radio.keep(d, radius, rng, vectors=vec,
                      pattern_a=None if patterns is None else patterns[q])
    return p[keep], q[keep]


def with_points(adjacency: sparse.csr_matrix, point_ids: np.ndarray,
                node_ids: np.ndarray, n_points: int) -> sparse.csr_matrix:
    """The graph with V broadcast points appended as vertices N..N+V-1, as sources only.

    A point has out-links to the static nodes that hear it and no in-links: a broadcast
    starts a flood but never relays one (the mobile beacon has moved on), so a BFS from
    any source crosses static nodes only. Hop counts *to* a point come from
    :func:`hops_to_points`.

    Returns
    -------
    scipy.sparse.csr_matrix, shape (N + V, N + V)
        Directed (CSR rows are out-links), float64, sorted indices.
    """
    n = adjacency.shape[0]
    coo = adjacency.tocoo()
    rows = np.concatenate([coo.row, n + point_ids]).astype(np.int64)
    cols = np.concatenate([coo.col, node_ids]).astype(np.int64)
    m = sparse.csr_matrix((np.ones(rows.size), (rows, cols)), shape=(n + n_points,) * 2)
    m.sum_duplicates()
    m.data[:] = 1.0
    m.sort_indices()
    return m


def hops_to_points(hops: np.ndarray, point_ids: np.ndarray, node_ids: np.ndarray,
                   n_points: int) -> np.ndarray:
    """Hop counts from each source to each broadcast point.

    A point is one hop beyond the nearest node that hears it:
    ``h(s, p) = 1 + min over nodes u hearing p of h(s, u)``.

    Parameters
    ----------
    hops : ndarray of uint16, shape (S, N)
        Source-to-static-node hop counts.
    point_ids, node_ids : ndarray of int, shape (L,)
        The (point, node) links, sorted by point.

    Returns
    -------
    ndarray of uint16, shape (S, V)
    """
    out = np.full((hops.shape[0], n_points), UNREACHABLE, dtype=np.uint16)
    if point_ids.size == 0:
        return out
    heard = np.unique(point_ids)
    starts = np.searchsorted(point_ids, heard)
    low = np.minimum.reduceat(hops[:, node_ids], starts, axis=1)
    out[:, heard] = np.where(low == UNREACHABLE, UNREACHABLE, low + 1)
    return out


def hop_counts(adjacency: sparse.csr_matrix, sources: np.ndarray, *,
               progress: Progress | None = None,
               cancelled: Cancelled | None = None) -> np.ndarray:
    """Minimum hop counts from each source to every vertex, by breadth-first search.

    Parameters
    ----------
    adjacency : scipy.sparse.csr_matrix, shape (N, N)
        Symmetric, float64, sorted indices (as :func:`build_adjacency` makes it).
    sources : ndarray of int, shape (S,)

    Returns
    -------
    ndarray of uint16, shape (S, N)
        ``hops[s, v]``, 0 at the source, :data:`UNREACHABLE` where there is no path.

    Notes
    -----
    ``breadth_first_order`` returns the vertices in BFS order with their predecessors.
    In BFS order the position of a vertex's parent never decreases, so each level ends
    where the parents' positions pass the end of the previous level: one ``searchsorted``
    per level turns the order into depths without a Python loop over vertices.
    """
    n = adjacency.shape[0]
    sources = np.asarray(sources, dtype=np.int64)
    hops = np.full((sources.size, n), UNREACHABLE, dtype=np.uint16)
    pos = np.empty(n, dtype=np.int64)
    for k, s in enumerate(sources):
        if k % 16 == 0:
            check(cancelled)
            report(progress, k / max(sources.size, 1), f"hop counts {k}/{sources.size}")
        order, pred = csgraph.breadth_first_order(adjacency, int(s), directed=True,
                                                  return_predecessors=True)
        pos[order] = np.arange(order.size)
        parent_pos = pos[pred[order[1:]]]
        bounds = [0, 1]
        while bounds[-1] < order.size:
            bounds.append(1 + int(np.searchsorted(parent_pos, bounds[-1], side="left")))
        if len(bounds) - 1 > UNREACHABLE:
            raise BeaconInputError(f"a shortest path has more than {UNREACHABLE - 1} hops; "
                                   "use a larger radius or a smaller region")
        depth = np.repeat(np.arange(len(bounds) - 1, dtype=np.uint16), np.diff(bounds))
        hops[k, order] = depth
    report(progress, 1.0, "hop counts done")
    return hops


def components(adjacency: sparse.csr_matrix) -> np.ndarray:
    """Connected-component label of every vertex, shape (N,)."""
    return csgraph.connected_components(adjacency, directed=False)[1]
