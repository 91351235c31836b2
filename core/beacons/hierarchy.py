"""The multi-mobile-beacon hierarchy positioning algorithm in 3D (§3.3, Fig. 8).

1. Several mobile beacons fly 3D routes (:mod:`.paths`) and broadcast virtual beacons;
   with the static beacons they are the primary anchors. Hop counts flood from every
   anchor; hop sizes follow eq. (10) pooled over all anchors, and a node takes the hop size
   of its nearest anchor (as in TMB-DV-Hop, :mod:`.mobile`).
2. Level 0: each node picks its anchor set by coplanarity degree
   (:mod:`.coplanarity`) and multilaterates from that set (eq. 11).
3. A node is *localized well* when the RMS range residual of its solution,
   ``sqrt(mean((|x - a_i| - L_i)^2))``, is at most ``accept`` x R, its set's degree
   reaches ``target``, and the estimate lies in the region's box grown by R. Such nodes
   become *secondary beacons* at their estimated positions.
4. Level k + 1: the nodes not yet localized well are localized again, with the primary
   and all secondary anchors as candidates (hop counts from the secondary beacons by one
   more BFS). Repeat for ``levels`` levels or until no node is added.

A node never accepted keeps its estimate with the smallest residual (it is localized, not
trusted as a reference); a node with no usable set stays unlocalized.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..progress import Cancelled, Progress, check, report, sub_progress
from .checks import BeaconInputError, in_range, positive_int
from .coplanarity import nearest_candidates, select_anchor_sets
from .dvhop import Localization, anchor_hops, hop_sizes, node_hop_sizes, require_anchors
from .graph import UNREACHABLE, hop_counts
from .mobile import MobilePlan, anchors_with_virtual, virtual_beacons
from .multilateration import DEFAULT_SOLVER, Solver, multilaterate_sets


@dataclass(frozen=True)
class HierarchyOptions:
    """Tuning of the hierarchy (defaults documented in docs/algorithms.md).

    Parameters
    ----------
    levels : int
        Localization levels (1: no secondary beacons).
    start, largest : int
        Initial and largest anchor-set sizes.
    pool : int
        Nearest anchors considered as candidates.
    target : float
        Coplanarity degree a set should reach.
    accept : float
        Largest RMS range residual, as a fraction of R, of a node localized well.
    """

    levels: int = 3
    start: int = 24
    largest: int = 32
    pool: int = 48
    target: float = 0.5
    accept: float = 0.25

    def __post_init__(self) -> None:
        positive_int("levels", self.levels)
        positive_int("set size", self.start, minimum=4)
        if self.largest < self.start or self.pool < self.largest:
            raise BeaconInputError("hierarchy needs start <= largest <= pool set sizes")
        in_range("coplanarity target", self.target, 0.0, 1.0)
        in_range("acceptance residual", self.accept, 0.0, 10.0)


def _level(apos: np.ndarray, hops: np.ndarray, sizes: np.ndarray, nodes: np.ndarray,
           opts: HierarchyOptions, solver: Solver):
    """Localize ``nodes`` from anchors ``apos`` (A, 3) with hops (A, N); returns estimates
    (M, 3), residual RMS (M,) metres, and set degree (M,)."""
    h = hops[:, nodes].T                                      # (M, A)
    idx, valid = nearest_candidates(h, opts.pool)
    valid &= np.isfinite(sizes[nodes])[:, None]
    cand = apos[idx]                                          # (M, P, 3)
    dist = sizes[nodes][:, None] * np.take_along_axis(h, idx, axis=1).astype(float)
    chosen, degree = select_anchor_sets(cand, valid, start=opts.start,
                                        largest=opts.largest, target=opts.target)
    est = multilaterate_sets(cand, np.where(chosen, dist, np.nan), chosen,
                             refine=solver.refine, min_degree=solver.min_degree,
                             reference=solver.reference)
    r = np.linalg.norm(est[:, None, :] - cand, axis=-1) - dist
    w = chosen.astype(float)
    with np.errstate(invalid="ignore"):
        resid = np.sqrt(np.nansum(w * r ** 2, 1) / np.maximum(w.sum(1), 1))
    resid = np.where(np.isfinite(est).all(1), resid, np.inf)
    return est, resid, degree


def hierarchy(network, plan: MobilePlan, rng: np.random.Generator, *,
              options: HierarchyOptions | None = None, solver: Solver = DEFAULT_SOLVER,
              progress: Progress | None = None,
              cancelled: Cancelled | None = None) -> Localization:
    """Multi-mobile-beacon hierarchy localization.

    Parameters
    ----------
    network : Network
        A 3D network.
    plan : MobilePlan
        The mobile beacons (``count`` of them).
    rng : numpy.random.Generator
    options : HierarchyOptions, optional

    Returns
    -------
    Localization
        With ``levels``: the level each node was accepted at (-1 if never; beacons 0).
    """
    if network.dim != 3:
        raise BeaconInputError("the hierarchy algorithm is 3D: give --dim 3 (in 2D use "
                               "tmb-dv-hop)")
    opts = options or HierarchyOptions()
    pos, n, r = network.positions, network.positions.shape[0], network.radius
    report(progress, 0.0, "mobile beacons")
    points, groups = virtual_beacons(network, plan, rng)
    graph, apos, avert, _, links = anchors_with_virtual(network, points, groups, rng)
    require_anchors(len(apos), 3, "hierarchy")
    hops_all = hop_counts(graph, avert, progress=sub_progress(progress, 0.0, 0.5),
                          cancelled=cancelled)
    hops = hops_all[:, :n]
    sizes = node_hop_sizes(hops, hop_sizes(apos, anchor_hops(hops, avert, links)))
    unreachable = hops.min(axis=0) == UNREACHABLE
    beacons = network.beacon_ids
    est = np.full((n, 3), np.nan)
    est[beacons] = pos[beacons]
    best = np.full(n, np.inf)
    level = np.full(n, -1)
    level[beacons] = 0
    lo = -r
    hi = network.region.side + r
    anchors_pos, anchors_hops = apos, hops
    for k in range(opts.levels):
        check(cancelled)
        report(progress, 0.5 + 0.5 * k / opts.levels, f"level {k}")
        todo = np.flatnonzero((level < 0) & ~unreachable)
        if todo.size == 0:
            break
        e, resid, degree = _level(anchors_pos, anchors_hops, sizes, todo, opts, solver)
        better = resid < best[todo]
        est[todo[better]] = e[better]
        best[todo[better]] = resid[better]
        good = (resid <= opts.accept * r) & (degree >= opts.target) \
            & np.all((e >= lo) & (e <= hi), axis=1)
        if not good.any() or k == opts.levels - 1:
            level[todo[good]] = k
            break
        new = todo[good]
        level[new] = k
        sec = np.flatnonzero((level >= 0) & ~network.is_beacon)
        sec_hops = hop_counts(network.adjacency, sec, cancelled=cancelled)
        anchors_pos = np.vstack([apos, est[sec]])
        anchors_hops = np.vstack([hops, sec_hops])
    report(progress, 1.0, "localized")
    return Localization(est, unreachable, points, level)
