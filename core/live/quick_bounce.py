"""A bounce placed within milliseconds, for the provisional live call.

The pixel fit (:mod:`courtside.core.tracking.pixel_analysis`) places a bounce to a
millimetre, but takes a few tenths of a second; a live call wants an answer within a tenth.
Here each side of the bounce is fitted, over its last (first) tenth of a second of
triangulated points, with a quadratic in time per coordinate (constant acceleration: over
0.1 s, drag and spin change the ball's acceleration by a few per cent, which the quadratic's
fit absorbs to about a millimetre), by one linear least squares each. The touch is where the
incoming fit's centre reaches one ball radius above the ground, the lift-off where the
outgoing fit's does; their covariance comes from the fits' residuals (the points' scatter,
every coordinate's correlation kept) propagated to the crossing, the crossing time's own
error included. This is the "average of two extrapolations" that the pixel fit replaced for
final calls: it is what the provisional call is made of, and the final call corrects it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..geometry.rig import Rig
from ..geometry.triangulate import triangulate
from ..tracking.line_call import LineCall, call_skidding_bounce
from ..tracking.physics import BALL_RADIUS

SIDE_S = 0.1
"""How much of each side of the bounce is fitted, s."""
GUARD_FRAMES = 2
"""Frames left out on each side of the bounce's lowest point (the ball is on the ground)."""
MIN_SIDE_POINTS = 8


@dataclass(frozen=True)
class QuickBounce:
    """A bounce from the quadratic fits (see the module).

    Attributes
    ----------
    t : float
        Time of the first touch, s (the left camera's clock).
    xy, xy_end : ndarray, shape (2,)
        Ball centre at the touch and at lift-off, court frame, m.
    cov : ndarray, shape (4, 4)
        Joint covariance of ``(xy, xy_end)``, m^2.
    normal_speed_mps : float
        The incoming vertical speed.
    call : LineCall
    """

    t: float
    xy: np.ndarray
    xy_end: np.ndarray
    cov: np.ndarray
    normal_speed_mps: float
    call: LineCall


def synchronized_points(rig: Rig, slots: np.ndarray, uv: np.ndarray, offset_frames: float
                        ) -> np.ndarray:
    """Triangulate each left centre with the right camera's centre at the same instant.

    The right camera's slot ``j`` shows the instant of the left slot ``j - offset_frames``,
    so the right centre at left slot ``i`` lies at right slot ``i + offset_frames``: it is
    interpolated linearly between the right centres on either side.

    Parameters
    ----------
    slots : ndarray, shape (N,)
        Increasing frame slots of one flight.
    uv : ndarray, shape (N, 2, 2)
        The left and the right pixel centre at each slot.
    offset_frames : float

    Returns
    -------
    ndarray, shape (N, 3)
    """
    s = np.asarray(slots, float)
    right = uv[:, 1]
    if len(s) > 1:
        at = s + offset_frames
        right = np.column_stack([np.interp(at, s, right[:, k]) for k in (0, 1)])
    return triangulate(uv[:, 0], right, rig).points


def _fit_side(t: np.ndarray, xyz: np.ndarray, t0: float):
    """Quadratic fit about ``t0``: coefficients (3, 3) (rows 1, tau, tau^2), the
    coefficients' unscaled covariance (3, 3), and the residual covariance (3, 3)."""
    tau = t - t0
    A = np.column_stack([np.ones_like(tau), tau, tau * tau])
    coef, *_ = np.linalg.lstsq(A, xyz, rcond=None)
    res = xyz - A @ coef
    dof = max(len(t) - 3, 1)
    sigma = res.T @ res / dof
    S = np.linalg.inv(A.T @ A)
    return coef, S, sigma


def _crossing(coef: np.ndarray, side: str) -> float | None:
    """The tau where the fitted centre is one ball radius above the ground, on the
    descending side (``"in"``) or the ascending side (``"out"``); None when it never is."""
    c0, c1, c2 = coef[0, 2] - BALL_RADIUS, coef[1, 2], coef[2, 2]
    roots = np.roots([c2, c1, c0]) if abs(c2) > 1e-12 else np.array([-c0 / c1])
    roots = roots[np.isreal(roots)].real
    if roots.size == 0:
        return None
    vz = c1 + 2 * c2 * roots
    ok = roots[vz < 0] if side == "in" else roots[vz > 0]
    if ok.size == 0:
        return None
    return float(ok[np.argmin(np.abs(ok))])


def _point_and_cov(coef: np.ndarray, S: np.ndarray, sigma: np.ndarray, tau: float
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    g = np.array([1.0, tau, tau * tau])
    p = g @ coef
    v = np.array([0.0, 1.0, 2.0 * tau]) @ coef
    # the crossing time moves with the height: d tau = -dz / vz
    J = np.column_stack([np.eye(2), -v[:2] / v[2]])
    return p[:2], float(g @ S @ g) * (J @ sigma @ J.T), v


def quick_bounce(rig: Rig, slots: np.ndarray, xyz: np.ndarray, uv: np.ndarray, event_slot: int,
                 fps: float, *,
                 offset_frames: float = 0.0, line_set: str = "singles",
                 serve_box: str | None = None) -> QuickBounce | None:
    """Place and call a bounce from the points on either side of it (see the module).

    Parameters
    ----------
    rig : Rig
        Registered to the court.
    slots : ndarray, shape (N,)
        Frame slots of the rally's stereo points near the bounce, increasing.
    xyz : ndarray, shape (N, 3)
        The points as triangulated frame pair by frame pair (used as they are when the
        cameras are synchronized to the frame).
    uv : ndarray, shape (N, 2, 2)
        Their left and right pixel centres (triangulated again, each left centre with the
        right one interpolated to its instant, when they are not).
    event_slot : int
        The slot of the track's lowest point at the bounce
        (:func:`~courtside.core.tracking.segments.find_events`).
    fps : float
    offset_frames : float
        The right camera's offset beyond the pairing's whole frames.

    Returns
    -------
    QuickBounce or None
        None when a side has fewer than :data:`MIN_SIDE_POINTS` points, or a fit does not
        reach the ground.
    """
    s = np.asarray(slots, float)
    side = SIDE_S * fps
    inc = (s >= event_slot - side) & (s <= event_slot - GUARD_FRAMES)
    out = (s >= event_slot + GUARD_FRAMES) & (s <= event_slot + side)
    if inc.sum() < MIN_SIDE_POINTS or out.sum() < MIN_SIDE_POINTS:
        return None
    t0 = event_slot / fps
    fits = []
    for mask in (inc, out):
        pts = synchronized_points(rig, s[mask], uv[mask], offset_frames) \
            if abs(offset_frames) > 1e-3 else np.asarray(xyz, float)[mask]
        fits.append(_fit_side(s[mask] / fps, pts, t0))
    tau_in = _crossing(fits[0][0], "in")
    tau_out = _crossing(fits[1][0], "out")
    if tau_in is None or tau_out is None:
        return None
    xy, cov_in, v_in = _point_and_cov(*fits[0], tau_in)
    xy_end, cov_out, _ = _point_and_cov(*fits[1], tau_out)
    cov = np.zeros((4, 4))
    cov[:2, :2], cov[2:, 2:] = cov_in, cov_out
    vn = abs(float(v_in[2]))
    lc = call_skidding_bounce(xy, xy_end, cov, normal_speed_mps=vn, line_set=line_set,
                              serve_box=serve_box)
    return QuickBounce(t0 + tau_in, xy, xy_end, cov, vn, lc)
