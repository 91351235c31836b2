"""The colours of the court view (:class:`~.court_3d_view.Court3DView`) and their key.

The ball path is coloured by speed, from :data:`SPEED_COLOURS` (slow) to the last (fast),
over a range in km/h rounded out to 10 km/h (:func:`nice_range_kmh`); bounces take their
call's colour, and the court, its run-off and its lines the palette's
(:data:`~.style.PALETTE`), as in the bounce close-up.
"""

from __future__ import annotations

import numpy as np
from PySide6.QtGui import QColor

from .style import PALETTE

#: Slow to fast: the ball path's colours (each drawn over a dark edge, so that they read on
#: the blue court and on a light background alike).
SPEED_COLOURS: tuple[str, ...] = ("#fff23a", "#ffa21a", "#f0452a", "#b3126e")
NO_SPEED_COLOUR = "#9a9a9a"
IN_COLOUR = PALETTE.calls["IN"]
OUT_COLOUR = PALETTE.calls["OUT"]
BALL_COLOUR = "#d7f23c"            # tennis-ball yellow
CAMERA_COLOUR = PALETTE.camera
NET_COLOUR = "#2a2a2a"
#: The court and its run-off in 3D (the palette's), and paler in the 2D projections, where
#: the path and the marks are drawn over them in thinner lines.
COURT_COLOUR_3D, SURROUND_COLOUR_3D = PALETTE.court_surface, PALETTE.court_surround
COURT_COLOUR_2D, SURROUND_COLOUR_2D = "#a9c4e2", "#c2dab8"
LINE_COLOUR = PALETTE.court_lines
KMH_PER_MPS = 3.6


def nice_range_kmh(speeds_mps: np.ndarray) -> tuple[float, float]:
    """The colour bar's range: the finite speeds in km/h, rounded out to 10 km/h.

    Parameters
    ----------
    speeds_mps : ndarray, shape (N,)
        Speeds in m/s; NaN are left out.

    Returns
    -------
    (lo, hi) : tuple of float
        km/h, ``hi >= lo + 10``; (0, 200) without a finite speed.
    """
    kmh = speeds_mps[np.isfinite(speeds_mps)] * KMH_PER_MPS
    if not len(kmh):
        return 0.0, 200.0
    lo, hi = 10.0 * np.floor(kmh.min() / 10.0), 10.0 * np.ceil(kmh.max() / 10.0)
    return float(lo), float(max(hi, lo + 10.0))


def speed_rgba(speeds_mps: np.ndarray, lo_kmh: float, hi_kmh: float) -> np.ndarray:
    """The colour of each speed on the scale ``lo_kmh`` .. ``hi_kmh``.

    Parameters
    ----------
    speeds_mps : ndarray, shape (N,)
        m/s; NaN is :data:`NO_SPEED_COLOUR`.
    lo_kmh, hi_kmh : float
        The ends of the scale (km/h); speeds beyond take the end colours.

    Returns
    -------
    ndarray, shape (N, 4)
        RGBA in [0, 1].
    """
    stops = np.array([QColor(c).getRgbF()[:4] for c in SPEED_COLOURS])
    f = (np.asarray(speeds_mps, dtype=float) * KMH_PER_MPS - lo_kmh) / (hi_kmh - lo_kmh)
    pos = np.clip(np.nan_to_num(f, nan=0.0), 0.0, 1.0) * (len(stops) - 1)
    k = np.minimum(pos.astype(int), len(stops) - 2)
    t = (pos - k)[:, None]
    rgba = stops[k] * (1.0 - t) + stops[k + 1] * t
    rgba[~np.isfinite(f)] = QColor(NO_SPEED_COLOUR).getRgbF()[:4]
    return rgba


__all__ = ["BALL_COLOUR", "CAMERA_COLOUR", "COURT_COLOUR_2D", "COURT_COLOUR_3D", "IN_COLOUR",
           "KMH_PER_MPS", "LINE_COLOUR", "NET_COLOUR", "NO_SPEED_COLOUR", "OUT_COLOUR",
           "SPEED_COLOURS", "SURROUND_COLOUR_2D", "SURROUND_COLOUR_3D", "nice_range_kmh",
           "speed_rgba"]
