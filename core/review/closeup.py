"""The bounce close-up: the line and the ball's footprint to scale, the 95% uncertainty
ellipse of the bounce point, the margin in mm and whether it is too close to call, and the
line's outside edge the margin is measured to.

Everything is in court metres (``x`` along the court, ``y`` across); a widget only scales
and draws it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..court.model import court_lines
from ..tracking.pipeline import BounceCall

CHI2_95_2DOF = 5.991   # the 95% quantile of the chi-square distribution with 2 dof


@dataclass(frozen=True)
class BounceCloseup:
    """What the close-up of one bounce shows.

    Attributes
    ----------
    xy : ndarray, shape (2,)
        Centre of the footprint's deciding patch (the one nearest the line's outside:
        the centre of the ball's only patch, or of the patch of a skidding ball that
        decides the call), court frame, m.
    line : str
        The deciding line.
    call : {"IN", "OUT"}
    margin_mm, sigma_mm : float
        Signed margin (positive inside) and its standard deviation, mm.
    confidence : float
        Probability that the call is right.
    too_close : bool
        ``|margin| < 2 sigma``: the call stands, but it is too close to call with
        confidence.
    footprint_radius_m : float
        Radius of the ball's contact patch, m.
    ellipse_axes_m : ndarray, shape (2,)
        Semi-axes (major, minor) of the 95% uncertainty ellipse of ``xy``, m.
    ellipse_angle_rad : float
        Angle of the major axis from the court's x axis (towards y), in (-pi/2, pi/2].
    line_polygons : tuple of ndarray, each shape (4, 2)
        Every painted line rectangle that meets the window, clipped to it, court metres,
        counter-clockwise.
    line_names : tuple of str
        The name of each of ``line_polygons``.
    window_m : float
        Half-size of the square window around ``xy``.
    speed_in_kmh, speed_out_kmh : float
        Ball speed before and after the bounce (NaN when unknown).
    t : float
        Time of the bounce, s.
    trail_centres_m : ndarray, shape (S, 2), or None
        The footprint's contact patches from the first touch to the lift-off (a ball that
        skidded), their centres; None for a footprint of one patch at ``xy``.
    trail_radii_m : ndarray, shape (S,), or None
        Their radii.
    edge_point_m : ndarray, shape (2,), or None
        The foot of ``xy`` on the outside edge of the deciding line, where the margin is
        measured to (:func:`outer_edge`), court frame, m.
    edge_normal : ndarray, shape (2,), or None
        The unit normal of that edge, pointing into the court (into the area the ball
        must land in): ``margin = (xy - edge_point_m) @ edge_normal + footprint_radius_m``
        (in m), except for a ball beyond a corner of that area, whose margin is measured
        to the corner. Both are None when the deciding line is not one of the court
        model's (a track written by another tool).
    """

    xy: np.ndarray
    line: str
    call: str
    margin_mm: float
    sigma_mm: float
    confidence: float
    too_close: bool
    footprint_radius_m: float
    ellipse_axes_m: np.ndarray
    ellipse_angle_rad: float
    line_polygons: tuple[np.ndarray, ...]
    window_m: float
    speed_in_kmh: float
    speed_out_kmh: float
    t: float
    edge_point_m: np.ndarray | None
    edge_normal: np.ndarray | None
    line_names: tuple[str, ...] = ()
    trail_centres_m: np.ndarray | None = None
    trail_radii_m: np.ndarray | None = None


def uncertainty_ellipse(cov_xy: np.ndarray, *, chi2: float = CHI2_95_2DOF
                        ) -> tuple[np.ndarray, float]:
    """Semi-axes and orientation of the confidence ellipse of a 2D Gaussian.

    Parameters
    ----------
    cov_xy : ndarray, shape (2, 2)
        Covariance, m^2.
    chi2 : float
        The chi-square quantile (2 dof) of the confidence level: 5.991 for 95%.

    Returns
    -------
    axes : ndarray, shape (2,)
        Semi-axes, major first: ``sqrt(chi2 * eigenvalue)``.
    angle : float
        Angle of the major axis from the x axis, radians, in (-pi/2, pi/2].
    """
    C = np.asarray(cov_xy, dtype=float).reshape(2, 2)
    if not np.all(np.isfinite(C)):
        raise ValueError("the covariance holds NaN or infinity")
    C = 0.5 * (C + C.T)
    vals, vecs = np.linalg.eigh(C)          # ascending
    vals = np.clip(vals, 0.0, None)
    axes = np.sqrt(chi2 * vals[::-1])
    major = vecs[:, 1]
    angle = float(np.arctan2(major[1], major[0]))
    if angle <= -np.pi / 2:
        angle += np.pi
    elif angle > np.pi / 2:
        angle -= np.pi
    return axes, angle


def lines_in_window(centre: np.ndarray, window_m: float
                    ) -> tuple[tuple[np.ndarray, ...], tuple[str, ...]]:
    """Every painted line rectangle meeting the square ``centre +- window_m``, clipped.

    Returns
    -------
    polygons : tuple of ndarray, each shape (4, 2)
    names : tuple of str
    """
    cx, cy = (float(v) for v in np.asarray(centre, dtype=float).reshape(2))
    wx0, wx1, wy0, wy1 = cx - window_m, cx + window_m, cy - window_m, cy + window_m
    polys, names = [], []
    for line in court_lines():
        x0, x1 = max(line.x0, wx0), min(line.x1, wx1)
        y0, y1 = max(line.y0, wy0), min(line.y1, wy1)
        if x1 > x0 and y1 > y0:
            polys.append(np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]]))
            names.append(line.name)
    return tuple(polys), tuple(names)


def outer_edge(line: str, xy: np.ndarray, *, margin_m: float, footprint_radius_m: float
               ) -> tuple[np.ndarray, np.ndarray] | None:
    """Where the margin of a call on ``line`` is measured: the line's outside edge.

    Court dimensions are to the outside of the lines (:mod:`courtside.core.court.model`),
    and a line lies inside the area it bounds, so the edge that decides is the side of the
    painted rectangle away from that area: a baseline's or a sideline's outer side, a
    service line's side away from the net. The centre service line and the net bound a
    service box on either side; the track does not say which box a serve was aimed at (the
    call was made knowing it), so for those two the side is the one on which the recorded
    margin is measured.

    Parameters
    ----------
    line : str
        The deciding line, a name of :func:`courtside.core.court.model.court_lines` or
        ``"net"``.
    xy : ndarray, shape (2,)
        Footprint centre, court frame, m.
    margin_m : float
        The call's signed margin, m (positive inside).
    footprint_radius_m : float
        Radius of the ball's contact patch, m.

    Returns
    -------
    (point, normal) or None
        ``point`` (2,) is the foot of ``xy`` on the edge, ``normal`` (2,) the edge's unit
        normal into the court, so that ``margin = (xy - point) @ normal + radius`` except
        beyond a corner of the court (there the margin is measured to the corner). None
        for a line the court model does not know.
    """
    p = np.asarray(xy, dtype=float).reshape(2)
    r = float(footprint_radius_m)
    if line == "net":                  # x = 0, either half's service boxes beyond it
        candidates = [(0, 0.0, 1.0), (0, 0.0, -1.0)]
    else:
        rect = next((c for c in court_lines() if c.name == line), None)
        if rect is None:
            return None
        # A line across the court (a baseline, a service line) is measured along x.
        axis = 0 if rect.x1 - rect.x0 < rect.y1 - rect.y0 else 1
        lo, hi = (rect.x0, rect.x1) if axis == 0 else (rect.y0, rect.y1)
        if np.isclose(abs(lo), abs(hi)):   # the centre service line: a box either side
            candidates = [(axis, lo, 1.0), (axis, hi, -1.0)]
        elif abs(lo) > abs(hi):            # the area lies towards the centre of the court
            candidates = [(axis, lo, 1.0)]
        else:
            candidates = [(axis, hi, -1.0)]
    axis, value, sign = min(candidates, key=lambda c: abs(
        c[2] * (p[c[0]] - c[1]) + r - float(margin_m)))
    point, normal = p.copy(), np.zeros(2)
    point[axis], normal[axis] = value, sign
    return point, normal


def bounce_closeup(b: BounceCall, *, window_m: float = 0.25) -> BounceCloseup:
    """The close-up of one bounce.

    Parameters
    ----------
    b : BounceCall
    window_m : float
        Half-size of the square window around the bounce that the close-up shows, m.

    Returns
    -------
    BounceCloseup
    """
    if not (np.isfinite(window_m) and window_m > 0):
        raise ValueError(f"window_m must be positive, got {window_m}")
    xy = np.asarray(b.xy, dtype=float).reshape(2).copy()
    axes, angle = uncertainty_ellipse(b.cov_xy)
    lc = b.call
    radius = float(lc.contact_radius_m)
    trail = _trail(b)
    if trail is not None:
        # the patch that decides: the one whose margin to the line is the call's
        edge0 = outer_edge(lc.line, xy, margin_m=float(lc.margin_m), footprint_radius_m=0.0)
        if edge0 is not None:
            margins = (trail[0] - edge0[0]) @ edge0[1] + trail[1]
            i = int(np.argmax(margins))
            xy, radius = trail[0][i].copy(), float(trail[1][i])
    polys, names = lines_in_window(xy, float(window_m))
    edge = outer_edge(lc.line, xy, margin_m=float(lc.margin_m), footprint_radius_m=radius)
    return BounceCloseup(
        xy=xy, line=lc.line, call=lc.call, margin_mm=1000.0 * float(lc.margin_m),
        sigma_mm=1000.0 * float(lc.sigma_m), confidence=float(lc.confidence),
        too_close=bool(abs(lc.margin_m) < 2.0 * lc.sigma_m),
        footprint_radius_m=radius, ellipse_axes_m=axes,
        ellipse_angle_rad=angle, line_polygons=polys, window_m=float(window_m),
        speed_in_kmh=float(b.speed_in_kmh), speed_out_kmh=float(b.speed_out_kmh),
        t=float(b.t), edge_point_m=None if edge is None else edge[0],
        edge_normal=None if edge is None else edge[1], line_names=names,
        trail_centres_m=None if trail is None else trail[0],
        trail_radii_m=None if trail is None else trail[1])


def _trail(b: BounceCall) -> tuple[np.ndarray, np.ndarray] | None:
    """The contact patches of a bounce that skidded, from its first touch to its lift-off
    (:func:`~courtside.core.tracking.line_call.footprint_patches`, with the compression that
    gives the call's largest patch), or None when the ball did not move on the court."""
    from ..tracking.line_call import footprint_patches
    from ..tracking.physics import BALL_RADIUS

    if b.xy_end is None or not np.all(np.isfinite(b.xy_end)) or \
            np.linalg.norm(np.asarray(b.xy_end) - np.asarray(b.xy)) < 1e-4:
        return None
    r = min(float(b.call.contact_radius_m), BALL_RADIUS)
    delta = BALL_RADIUS - np.sqrt(BALL_RADIUS ** 2 - r * r)       # the deepest compression
    _, centres, radii = footprint_patches(b.xy, b.xy_end, 0.0, delta_max_m=delta)
    return centres, radii
