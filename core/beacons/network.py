"""A static sensor network: seeded deployment of nodes and beacons, and its radio links.

:func:`make_network` is the one door: it checks the parameters, estimates the memory the
network will need (refusing before anything is allocated), deploys the nodes uniformly or
on a jittered grid, picks the beacons, and links the nodes with :mod:`.graph`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import sparse

from .checks import BeaconInputError, choice, in_range, positive, positive_int
from .graph import build_adjacency
from .memory import ensure_fits, estimate_network_bytes
from .radio import Radio
from .region import Region

DEPLOYMENTS = ("uniform", "grid")


@dataclass(frozen=True, eq=False)
class Network:
    """A deployed network.

    Attributes
    ----------
    positions : ndarray, shape (N, dim)
        True node positions, metres.
    is_beacon : ndarray of bool, shape (N,)
        Static beacons (they know their position).
    region : Region
    radius : float
        Nominal radio range R, metres.
    radio : Radio
    adjacency : scipy.sparse.csr_matrix, shape (N, N)
        Symmetric 0/1 links (float64 with sorted indices, what ``csgraph`` wants).
    patterns : ndarray, shape (N, 360), or None
        Per-node range factor by azimuth degree (DOI model only).
    """

    positions: np.ndarray
    is_beacon: np.ndarray
    region: Region
    radius: float
    radio: Radio
    adjacency: sparse.csr_matrix
    patterns: np.ndarray | None

    @property
    def dim(self) -> int:
        return int(self.positions.shape[1])

    @property
    def beacon_ids(self) -> np.ndarray:
        """Indices of the static beacons, shape (B,)."""
        return np.flatnonzero(self.is_beacon)


def deploy(region: Region, nodes: int, rng: np.random.Generator, *,
           deployment: str = "uniform", jitter: float = 0.5) -> np.ndarray:
    """Node positions in ``region``.

    Parameters
    ----------
    region : Region
    nodes : int
        N, the number of static nodes.
    rng : numpy.random.Generator
    deployment : {"uniform", "grid"}
        "uniform": independent uniform positions (rejection sampling in the box).
        "grid": N cells drawn from a square/cubic grid of about N cells that fits the region,
        each node moved from its cell centre by a uniform offset of up to
        ``jitter`` x half the grid step in each axis.
    jitter : float
        In [0, 1]; grid only.

    Returns
    -------
    ndarray, shape (N, dim)
    """
    dim, s = region.dim, region.side
    if deployment == "uniform":
        out = np.empty((0, dim))
        while len(out) < nodes:
            batch = rng.uniform(0.0, s, size=(int(1.3 * (nodes - len(out))) + 16, dim))
            out = np.vstack([out, batch[region.contains(batch)]])
        return out[:nodes]
    step = (region.volume / nodes) ** (1.0 / dim)
    while True:
        k = max(int(np.floor(s / step)), 1)
        axis = (np.arange(k) + 0.5) * (s / k)
        centres = np.stack(np.meshgrid(*([axis] * dim), indexing="ij"), -1).reshape(-1, dim)
        centres = centres[region.contains(centres)]
        if len(centres) >= nodes:
            break
        step *= 0.97
    cells = np.sort(rng.choice(len(centres), size=nodes, replace=False))
    h = s / k
    p = centres[cells] + rng.uniform(-0.5, 0.5, size=(nodes, dim)) * jitter * h
    outside = ~region.contains(p)
    p[outside] = centres[cells][outside]
    return p


def make_network(*, dim: int = 2, region: str = "square", side: float = 100.0,
                 nodes: int, beacons: int, radius: float, seed: int = 0,
                 deployment: str = "uniform", jitter: float = 0.5,
                 radio: Radio | None = None, extra_anchors: int = 0,
                 memory_limit: int | None = None) -> Network:
    """Deploy and link a seeded random network.

    Parameters
    ----------
    dim : {2, 3}
    region : {"square", "c", "o"}
    side : float
        Edge of the bounding square or cube, metres (> 0).
    nodes : int
        Every static node, beacons included (>= 2).
    beacons : int
        Static beacons among them (0 <= B <= N; algorithms needing dim+1 check it).
    radius : float
        Nominal radio range R, metres (> 0).
    seed : int
        Everything random comes from ``numpy.random.default_rng(seed)`` streams, so the
        same parameters and seed give the same network, on any machine.
    deployment : {"uniform", "grid"}
    jitter : float
        Grid jitter in [0, 1].
    radio : Radio, optional
        The link model (unit disk if omitted).
    extra_anchors : int
        Anchors the algorithm will add (virtual beacons), for the memory estimate.
    memory_limit : int, optional
        Bytes; default 80 % of the memory available now.

    Returns
    -------
    Network

    Raises
    ------
    BeaconInputError
        A parameter is missing, non-finite, out of range or inconsistent.
    NetworkTooLargeError
        The estimate exceeds ``memory_limit``; nothing was allocated.
    """
    reg = Region(region, int(dim), side)
    n = positive_int("nodes", nodes, minimum=2)
    b = positive_int("beacons", beacons, minimum=0)
    if b > n:
        raise BeaconInputError(f"beacons ({b}) cannot exceed nodes ({n}): --nodes counts "
                               "every static node, beacons included")
    r = positive("radius", radius)
    choice("deployment", deployment, DEPLOYMENTS)
    jit = in_range("jitter", jitter, 0.0, 1.0)
    radio = radio or Radio()
    ensure_fits(estimate_network_bytes(n, b + int(extra_anchors), reg, radio.reach_bound(r)),
                memory_limit, what=f"a network of {n} nodes with {b + extra_anchors} anchors")
    ss = np.random.SeedSequence(int(seed))
    deploy_rng, beacon_rng, radio_rng = (np.random.default_rng(s) for s in ss.spawn(3))
    positions = deploy(reg, n, deploy_rng, deployment=deployment, jitter=jit)
    is_beacon = np.zeros(n, dtype=bool)
    is_beacon[beacon_rng.choice(n, size=b, replace=False)] = True
    adjacency, patterns = build_adjacency(positions, r, radio, radio_rng)
    return Network(positions, is_beacon, reg, r, radio, adjacency, patterns)
