"""Estimate the memory a network will need, and refuse one that would not fit.

The estimate counts what the engine really allocates: positions, the KD-tree, candidate
pairs and the CSR adjacency (from the expected node degree, the density times the
volume of a ball of the link range, capped at N - 1), the uint16 hop counts from every
anchor to every node, and the float64 distance block used by multilateration (chunked,
so bounded). It is an estimate: boundary effects make the true degree a little smaller.
"""

from __future__ import annotations

import math
import os

from .checks import NetworkTooLargeError
from .region import Region

_CHUNK = 2_000_000  # entries of the float64 blocks used by dvhop / multilateration


def expected_degree(nodes: int, region: Region, reach: float) -> float:
    """Mean neighbour count of a uniform deployment, ignoring boundary effects."""
    ball = math.pi * reach ** 2 if region.dim == 2 else 4.0 / 3.0 * math.pi * reach ** 3
    return min(nodes - 1.0, nodes / region.volume * ball)


def estimate_network_bytes(nodes: int, anchors: int, region: Region, reach: float) -> int:
    """Bytes the engine needs for a network, its hop counts and its localization.

    Parameters
    ----------
    nodes, anchors : int
        Static nodes and anchors (static plus virtual beacons).
    region : Region
    reach : float
        Longest link, metres.
    """
    total = nodes + anchors
    edges = total * expected_degree(nodes, region, reach) / 2.0
    pairs = edges * (16 + 8 + 8 + 1)          # query_pairs int64 x2, distances, mask
    csr = 2 * edges * (8 + 4) + 8 * total      # float64 data + int32 indices, symmetric
    coords = total * region.dim * 8 * 4        # positions, tree, copies
    hops = anchors * total * (2 * 2 + 1)       # uint16 twice (a subset copy) + a bool mask
    per_node = total * 8 * 12                  # labels, estimates, hop sizes, masks
    return int(pairs * 1.5 + csr * 2 + coords + hops + per_node + _CHUNK * 8 * 6)


def available_bytes() -> int:
    """Memory available now (``MemAvailable`` on Linux), or 4 GB if it cannot be read."""
    try:
        with open("/proc/meminfo", encoding="ascii") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError):
        pass
    try:
        return int(os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
    except (ValueError, OSError, AttributeError):
        return 4 << 30


def ensure_fits(estimate: int, limit: int | None, *, what: str) -> None:
    """Raise :class:`NetworkTooLargeError` if ``estimate`` exceeds ``limit``.

    ``limit`` defaults to 80 % of :func:`available_bytes`.
    """
    cap = int(0.8 * available_bytes()) if limit is None else int(limit)
    if estimate > cap:
        raise NetworkTooLargeError(
            f"{what} needs about {estimate / 2**30:.1f} GiB but only {cap / 2**30:.1f} GiB "
            "may be used; use fewer nodes or anchors, a smaller radius, or a bigger machine")
