"""Baselines for context: Centroid and Amorphous.

- Centroid (Bulusu, Heidemann, Estrin 2000): a node is placed at the centroid of the
  beacons it hears directly (one hop); a node hearing none stays unlocalized.
- Amorphous (Nagpal, Shrobe, Bachrach 2003), 2D: hop counts are smoothed by averaging
  over the neighbours, ``s_i = (h_i + sum_{j in N(i)} h_j) / (|N(i)| + 1) - 0.5``, and the
  hop size comes from the mean neighbour count ``n`` alone (Kleinrock-Silvester),
  ``HopSize = R (1 + e^{-n} - int_{-1}^{1} exp(-(n / pi)(arccos t - t sqrt(1 - t^2))) dt)``;
  the node then multilaterates from ``HopSize x s_i``.
"""

from __future__ import annotations

import numpy as np
from scipy import integrate

from ..progress import Cancelled, Progress, report
from .checks import BeaconInputError
from .dvhop import Localization, multilaterate_from_hops, require_anchors
from .graph import UNREACHABLE, hop_counts
from .multilateration import DEFAULT_SOLVER, Solver


def centroid(network, *, progress: Progress | None = None,
             cancelled: Cancelled | None = None) -> Localization:
    """Centroid localization from the beacons heard directly.

    Returns
    -------
    Localization
    """
    beacons = network.beacon_ids
    require_anchors(beacons.size, 1, "centroid")
    report(progress, 0.0, "centroid")
    adj = network.adjacency
    pos = network.positions
    hear = adj[:, beacons]                                    # (N, B) sparse
    count = np.asarray(hear.sum(1)).ravel()
    with np.errstate(invalid="ignore", divide="ignore"):
        est = np.asarray(hear @ pos[beacons]) / count[:, None]
    est[count == 0] = np.nan
    est[beacons] = pos[beacons]
    hops = hop_counts(adj, beacons, cancelled=cancelled)
    report(progress, 1.0, "localized")
    return Localization(est, hops.min(axis=0) == UNREACHABLE, np.empty((0, network.dim)))


def kleinrock_silvester_hop_size(mean_degree: float, radius: float) -> float:
    """Expected distance per hop in a dense uniform 2D network (Amorphous)."""
    n = float(mean_degree)

    def f(t: float) -> float:
        return float(np.exp(-(n / np.pi) * (np.arccos(t) - t * np.sqrt(1 - t * t))))

    return radius * (1 + np.exp(-n) - integrate.quad(f, -1.0, 1.0)[0])


def amorphous(network, *, solver: Solver = DEFAULT_SOLVER, progress: Progress | None = None,
              cancelled: Cancelled | None = None) -> Localization:
    """Amorphous localization (2D).

    Returns
    -------
    Localization
    """
    if network.dim != 2:
        raise BeaconInputError("amorphous is a 2D algorithm (its hop size formula is "
                               "planar); give --dim 2 or use 3d-dv-hop")
    beacons = network.beacon_ids
    require_anchors(beacons.size, 2, "amorphous")
    adj = network.adjacency
    pos = network.positions
    hops = hop_counts(adj, beacons, cancelled=cancelled)     # (B, N)
    report(progress, 0.7, "smoothing hop counts")
    deg = np.asarray(adj.sum(1)).ravel()
    reach = hops != UNREACHABLE
    h = np.where(reach, hops, 0).astype(float)
    total = (adj @ h.T).T + h                                # (B, N)
    known = (adj @ reach.T.astype(float)).T + reach
    with np.errstate(invalid="ignore", divide="ignore"):
        smooth = total / known - 0.5
    smooth = np.where(reach, np.clip(smooth, 0.5, None), np.nan)
    smooth[np.arange(beacons.size), beacons] = 0.0
    size = kleinrock_silvester_hop_size(deg.mean(), network.radius)
    est = multilaterate_from_hops(pos[beacons], hops, np.full(pos.shape[0], size),
                                  solver=solver, cancelled=cancelled,
                                  distances=np.where(reach, smooth, 0.0) * size)
    est[beacons] = pos[beacons]
    report(progress, 1.0, "localized")
    return Localization(est, hops.min(axis=0) == UNREACHABLE, np.empty((0, 2)))
