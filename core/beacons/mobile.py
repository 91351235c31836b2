"""MB-DV-Hop and TMB-DV-Hop: DV-Hop with the broadcast points of mobile beacons (§3.3).

A mobile beacon moves along a route (:mod:`.paths`) and broadcasts its position every Δ
metres; every broadcast point is a *virtual beacon*: an anchor at a known position that
the static nodes in range hear directly. Virtual beacons are added to the graph as extra
vertices linked to the nodes that hear them, never to each other (the broadcasts happen
at different times, so they cannot relay), and flood hop counts like static beacons.
The static beacons stay anchors too: the mobile beacons add information to the same
network.

- MB-DV-Hop: one mobile beacon; DV-Hop on static and virtual beacons (eq. 9), each node
  taking the hop size of its nearest anchor.
- TMB-DV-Hop: three mobile beacons W1, W2, W3 at once ("one-off positioning"). Their
  virtual beacons share hop-size information: eq. (9) for anchor i sums over the anchors
  of all three sets (and the static beacons), and a node takes the hop size of its
  nearest anchor, whichever set it belongs to. ``share=True`` instead averages the hop
  sizes of the nearest anchor of each set; we measured it worse (it trades the local hop
  size for a global one), so it is an option, not the default (docs/algorithms.md).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..progress import Cancelled, Progress, report, sub_progress
from .checks import positive, positive_int
from .dvhop import Localization, localize_from_anchors, require_anchors
from .graph import UNREACHABLE, links_to_points, with_points
from .multilateration import DEFAULT_SOLVER, Solver
from .paths import broadcasts, routes


@dataclass(frozen=True)
class MobilePlan:
    """How the mobile beacons move and broadcast.

    Parameters
    ----------
    count : int
        Number of mobile beacons.
    path : {"scan", "waypoint", "spiral"}
    path_spacing : float
        Lane / turn / layer spacing, metres.
    broadcast_spacing : float
        Δ, metres between broadcasts.
    """

    count: int
    path: str
    path_spacing: float
    broadcast_spacing: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "count", positive_int("mobile beacons", self.count))
        object.__setattr__(self, "path_spacing", positive("path spacing", self.path_spacing))
        object.__setattr__(self, "broadcast_spacing",
                           positive("broadcast spacing", self.broadcast_spacing))


def virtual_beacons(network, plan: MobilePlan,
                    rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Broadcast points of every mobile beacon.

    Returns
    -------
    points : ndarray, shape (V, dim)
    groups : ndarray of int, shape (V,)
        Which mobile beacon (0 .. count-1) made each point.
    """
    pts, grp = [], []
    for k, route in enumerate(routes(network.region, plan.path, plan.count,
                                     plan.path_spacing, rng)):
        b = broadcasts(route, plan.broadcast_spacing, network.region)
        pts.append(b)
        grp.append(np.full(len(b), k, dtype=np.int64))
    return np.vstack(pts), np.concatenate(grp)


def anchors_with_virtual(network, points: np.ndarray, groups: np.ndarray,
                         rng: np.random.Generator):
    """The graph with the broadcast points appended, every anchor's position, vertex
    and group (static beacons get group ``-1``), and the broadcast links.

    Returns
    -------
    graph : scipy.sparse.csr_matrix, shape (N + V, N + V)
    positions : ndarray, shape (A, dim)
    vertices : ndarray of int, shape (A,)
    anchor_groups : ndarray of int, shape (A,)
    links : (point_ids, node_ids)
    """
    n = network.positions.shape[0]
    p, q = links_to_points(network.positions, points, network.radius, network.radio,
                           network.patterns, rng)
    graph = with_points(network.adjacency, p, q, len(points))
    static = network.beacon_ids
    positions = np.vstack([network.positions[static], points])
    vertices = np.concatenate([static, n + np.arange(len(points))])
    anchor_groups = np.concatenate([np.full(static.size, -1, np.int64), groups])
    return graph, positions, vertices, anchor_groups, (p, q)


def mobile_dv_hop(network, plan: MobilePlan, rng: np.random.Generator, *, share: bool,
                  solver: Solver = DEFAULT_SOLVER,
                  progress: Progress | None = None,
                  cancelled: Cancelled | None = None) -> Localization:
    """DV-Hop on static plus virtual beacons.

    Parameters
    ----------
    network : Network
    plan : MobilePlan
    rng : numpy.random.Generator
        Waypoints and quasi-unit-disk draws of the broadcast links.
    share : bool
        TMB-DV-Hop's per-set hop-size sharing (see the module notes).

    Returns
    -------
    Localization
    """
    report(progress, 0.0, "mobile beacons")
    points, groups = virtual_beacons(network, plan, rng)
    graph, apos, avert, agroups, links = anchors_with_virtual(network, points, groups, rng)
    require_anchors(len(apos), network.dim, "mobile dv-hop")
    n = network.positions.shape[0]
    est, hops = localize_from_anchors(graph, n, apos, avert,
                                      groups=agroups if share else None, links=links,
                                      solver=solver,
                                      progress=sub_progress(progress, 0.05, 1.0),
                                      cancelled=cancelled)
    beacons = network.beacon_ids
    est[beacons] = network.positions[beacons]
    return Localization(est, hops.min(axis=0) == UNREACHABLE, points)


def mb_dv_hop(network, plan: MobilePlan, rng: np.random.Generator, **kw) -> Localization:
    """MB-DV-Hop: one mobile beacon (``plan.count`` is taken as 1)."""
    plan = MobilePlan(1, plan.path, plan.path_spacing, plan.broadcast_spacing)
    return mobile_dv_hop(network, plan, rng, share=False, **kw)


def tmb_dv_hop(network, plan: MobilePlan, rng: np.random.Generator, *, share: bool = False,
               **kw) -> Localization:
    """TMB-DV-Hop: three mobile beacons sharing hop sizes (``plan.count`` is taken as 3)."""
    plan = MobilePlan(3, plan.path, plan.path_spacing, plan.broadcast_spacing)
    return mobile_dv_hop(network, plan, rng, share=share, **kw)
