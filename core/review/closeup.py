"""The bounce close-up: the line and the ball's footprint to scale, the 95% uncertainty
ellipse of the bounce point, the margin in mm and whether it is too close to call.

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
        Footprint centre, court frame, m.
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
    line_names: tuple[str, ...] = ()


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
    polys, names = lines_in_window(xy, float(window_m))
    lc = b.call
    return BounceCloseup(
        xy=xy, line=lc.line, call=lc.call, margin_mm=1000.0 * float(lc.margin_m),
        sigma_mm=1000.0 * float(lc.sigma_m), confidence=float(lc.confidence),
        too_close=bool(abs(lc.margin_m) < 2.0 * lc.sigma_m),
        footprint_radius_m=float(lc.contact_radius_m), ellipse_axes_m=axes,
        ellipse_angle_rad=angle, line_polygons=polys, window_m=float(window_m),
        speed_in_kmh=float(b.speed_in_kmh), speed_out_kmh=float(b.speed_out_kmh),
        t=float(b.t), line_names=names)
