"""Mobile-beacon routes and their broadcast points (virtual beacons).

A route is a polyline in the bounding box of the region. The mobile beacon broadcasts its
position every ``broadcast_spacing`` metres of arc length, starting at the first vertex;
broadcasts that fall outside the deployment region (over the notch of a C, the hole of an
O) are dropped, since no node could be there to use them as a reference.

Route kinds (``lane`` is the path spacing):

- ``"scan"``: a lawnmower, lanes ``lane`` apart; in 3D one lawnmower per layer, layers
  ``lane`` apart. Mobile beacon k of ``count`` shifts its lanes by ``k lane / count`` and
  odd k turn the lanes by 90 degrees, so several beacons criss-cross.
- ``"waypoint"``: random waypoint, straight legs between uniform random points, until the
  route is as long as the scan route with the same lane spacing (so kinds compare at
  equal path length).
- ``"spiral"``: an Archimedean spiral out from the centre, turns ``lane`` apart; in 3D one
  spiral per layer. Beacon k starts at phase ``2 pi k / count``.
"""

from __future__ import annotations

import numpy as np

from .checks import BeaconInputError, choice, positive
from .region import Region

PATHS = ("scan", "waypoint", "spiral")


def _layers(region: Region, lane: float, offset: float) -> np.ndarray:
    s = region.side
    if region.dim == 2:
        return np.array([np.nan])
    z = np.arange(lane / 2 + offset % lane, s, lane)
    return z if z.size else np.array([s / 2])


def _scan(region: Region, lane: float, k: int, count: int) -> np.ndarray:
    s = region.side
    offset = k * lane / count
    ys = np.arange(lane / 2 + offset % lane, s, lane)
    if ys.size == 0:
        ys = np.array([s / 2])
    verts = []
    for li, z in enumerate(_layers(region, lane, offset)):
        rows = ys if li % 2 == 0 else ys[::-1]
        for r, y in enumerate(rows):
            xs = (0.0, s) if r % 2 == 0 else (s, 0.0)
            for x in xs:
                verts.append((x, y) if region.dim == 2 else (x, y, z))
    v = np.array(verts, dtype=float)
    if k % 2 == 1:
        v[:, [0, 1]] = v[:, [1, 0]]
    return v


def _spiral(region: Region, lane: float, k: int, count: int) -> np.ndarray:
    s = region.side
    r_max = s / np.sqrt(2.0)
    theta = np.arange(0.0, 2 * np.pi * r_max / lane, 0.05)
    r = lane * theta / (2 * np.pi)
    phase = 2 * np.pi * k / count
    xy = np.stack([s / 2 + r * np.cos(theta + phase), s / 2 + r * np.sin(theta + phase)], 1)
    if region.dim == 2:
        return xy
    layers = _layers(region, lane, k * lane / count)
    parts = [np.column_stack([xy if i % 2 == 0 else xy[::-1], np.full(len(xy), z)])
             for i, z in enumerate(layers)]
    return np.vstack(parts)


def _length(v: np.ndarray) -> float:
    return float(np.sum(np.linalg.norm(np.diff(v, axis=0), axis=1)))


def _waypoint(region: Region, lane: float, rng: np.random.Generator) -> np.ndarray:
    target = _length(_scan(region, lane, 0, 1))
    pts = [rng.uniform(0, region.side, region.dim)]
    total = 0.0
    while total < target:
        nxt = rng.uniform(0, region.side, region.dim)
        total += float(np.linalg.norm(nxt - pts[-1]))
        pts.append(nxt)
    return np.array(pts)


def routes(region: Region, kind: str, count: int, lane: float,
           rng: np.random.Generator) -> list[np.ndarray]:
    """The polyline of each mobile beacon.

    Parameters
    ----------
    region : Region
    kind : {"scan", "waypoint", "spiral"}
    count : int
        Number of mobile beacons.
    lane : float
        Path spacing, metres.
    rng : numpy.random.Generator
        Waypoints.

    Returns
    -------
    list of ndarray, each shape (P_k, dim)
    """
    choice("path", kind, PATHS)
    lane = positive("path spacing", lane)
    if lane > region.side:
        raise BeaconInputError(f"path spacing ({lane:g} m) is larger than the side "
                               f"({region.side:g} m); use a spacing below the side")
    if kind == "scan":
        return [_scan(region, lane, k, count) for k in range(count)]
    if kind == "spiral":
        return [_spiral(region, lane, k, count) for k in range(count)]
    return [_waypoint(region, lane, rng) for _ in range(count)]


def broadcasts(route: np.ndarray, spacing: float, region: Region) -> np.ndarray:
    """Points every ``spacing`` metres along ``route`` that lie in ``region``.

    Parameters
    ----------
    route : ndarray, shape (P, dim)
    spacing : float
        Broadcast spacing Δ, metres.

    Returns
    -------
    ndarray, shape (V, dim)
    """
    spacing = positive("broadcast spacing", spacing)
    seg = np.linalg.norm(np.diff(route, axis=0), axis=1)
    arc = np.concatenate([[0.0], np.cumsum(seg)])
    s = np.arange(0.0, arc[-1] + 1e-9, spacing)
    pts = np.column_stack([np.interp(s, arc, route[:, c]) for c in range(route.shape[1])])
    return pts[region.contains(pts)]
