"""What the network view draws: :class:`NetworkPicture`, the look of its marks, and the
choices that keep a large network fast to draw.

Every kind of mark is drawn as one item: the error segments are grouped into
:data:`ERROR_BINS` colour bins (:func:`error_bins`); beyond :data:`LINK_BUDGET` links and
:data:`NODE_BUDGET` unknown nodes an even sample is drawn (:func:`decimate_links`,
:func:`shown_unknown`). The view passes the budgets it reads from its own module, so that a
benchmark can lift them there to time the undecimated drawing.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

LINK_BUDGET = 30_000
NODE_BUDGET = 20_000    # unknown nodes (and their error segments) drawn at most
ERROR_BINS = 12
ERROR_COLORMAP = "CET-L8"          # blue - magenta - yellow, dark enough on white
NODE_COLOUR = "#5a5a5a"
BEACON_COLOUR = "#d62728"
VIRTUAL_COLOUR = "#2ca02c"
PATH_COLOURS = ("#17becf", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2")
LINK_COLOUR = (120, 120, 120, 70)
UNLOCALIZED_COLOUR = "#000000"
HOVER_COLOUR = "#000000"


@dataclass
class NetworkPicture:
    """What :class:`~.network_view.NetworkView` draws (plain arrays; NaN rows where there
    is nothing).

    Attributes
    ----------
    positions : ndarray, shape (N, dim)
        True node positions, metres.
    is_beacon : ndarray of bool, shape (N,)
    estimates : ndarray, shape (N, dim), optional
        Estimated positions; NaN rows for unlocalized nodes.
    errors_r : ndarray, shape (N,), optional
        Each node's error as a fraction of R (NaN for beacons and unlocalized nodes).
    links : ndarray of int, shape (E, 2), optional
        Node index pairs.
    virtual_beacons : ndarray, shape (V, dim), optional
    paths : sequence of ndarray, each shape (P, dim)
        Mobile-beacon routes.
    title : str
    """

    positions: np.ndarray
    is_beacon: np.ndarray
    estimates: np.ndarray | None = None
    errors_r: np.ndarray | None = None
    links: np.ndarray | None = None
    virtual_beacons: np.ndarray | None = None
    paths: Sequence[np.ndarray] = field(default_factory=list)
    title: str = "Network"


def path_colour(k: int) -> str:
    """The colour of mobile-beacon path ``k`` (cycled)."""
    return PATH_COLOURS[k % len(PATH_COLOURS)]


def error_levels(errors_r: np.ndarray) -> float:
    """The top of the colour bar: the 99th percentile of the errors, rounded up to 0.1
    (at least 0.5), so one wild node does not wash out the others."""
    e = errors_r[np.isfinite(errors_r)]
    if e.size == 0:
        return 1.0
    return max(0.5, float(np.ceil(np.percentile(e, 99) * 10) / 10))


def decimate_links(links: np.ndarray, budget: int) -> np.ndarray:
    """At most ``budget`` links, an even stride through the list (deterministic)."""
    if len(links) <= budget:
        return links
    idx = np.linspace(0, len(links) - 1, budget).astype(np.int64)
    return links[idx]


def decimate_nodes(index: np.ndarray, budget: int) -> np.ndarray:
    """At most ``budget`` of the node indices ``index``, an even stride (deterministic)."""
    if len(index) <= budget:
        return index
    return index[np.linspace(0, len(index) - 1, budget).astype(np.int64)]


def shown_unknown(picture: NetworkPicture, budget: int) -> tuple[np.ndarray, np.ndarray]:
    """Indices of the unknown nodes drawn: (localized, unlocalized), together at most
    ``budget`` (:data:`NODE_BUDGET`, usually), an even sample of each, in proportion."""
    located = np.all(np.isfinite(picture.estimates), axis=1)
    plain = np.flatnonzero(~picture.is_beacon & located)
    unloc = np.flatnonzero(~picture.is_beacon & ~located)
    total = len(plain) + len(unloc)
    if total > budget:
        keep = max(1, round(budget * len(unloc) / total)) if len(unloc) else 0
        plain = decimate_nodes(plain, budget - keep)
        unloc = decimate_nodes(unloc, keep)
    return plain, unloc


def error_bins(errors_r: np.ndarray, shown: np.ndarray, levels: float) -> list[np.ndarray]:
    """Indices of the nodes among ``shown`` with an error, one array per colour bin
    (:data:`ERROR_BINS` bins over 0 .. ``levels``; errors beyond go to the last)."""
    ok = shown[np.isfinite(errors_r[shown])]
    b = np.clip((errors_r[ok] / levels * ERROR_BINS).astype(int), 0, ERROR_BINS - 1)
    return [ok[b == k] for k in range(ERROR_BINS)]


def segment_pairs(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Segments a[i] -> b[i] interleaved, shape (2M, dim), for ``connect="pairs"``."""
    out = np.empty((2 * len(a), a.shape[1]))
    out[0::2], out[1::2] = a, b
    return out


__all__ = ["BEACON_COLOUR", "ERROR_BINS", "ERROR_COLORMAP", "HOVER_COLOUR", "LINK_BUDGET",
           "LINK_COLOUR", "NODE_BUDGET", "NODE_COLOUR", "PATH_COLOURS", "UNLOCALIZED_COLOUR",
           "VIRTUAL_COLOUR", "NetworkPicture", "decimate_links", "decimate_nodes",
           "error_bins", "error_levels", "path_colour", "segment_pairs", "shown_unknown"]
