"""Splitting a 3D ball track into flight segments between bounces and hits (and breaks,
where the ball was out of play).

A bounce is where the height reaches a minimum near the ground while the vertical velocity
turns from down to up, or, where the track has a gap (a player hid the bounce from one
camera), where the ball went down into the gap and came up out of it and both sides reach
the ground within it; a hit is where the velocity along the court reverses (the racket).
Both are found on the raw points with a short smoothing window, then the segments between
them are fitted with the flight model, and each bounce is placed where the incoming and the
outgoing fits meet the ground (:func:`.bounce_location.bounce_point`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .physics import BALL_RADIUS, GRAVITY

BOUNCE_HEIGHT_M = 0.12   # ball centre below this at the minimum: a ground contact
MIN_SEGMENT_POINTS = 6
GAP_STEPS = 3.0
"""A time step this many times the track's usual one is a gap (the ball hidden in a view, by
a player or the net, or frames dropped)."""
BREAK_S = 0.5
"""No point for this long: the rally broke off (the ball went out of play, a video holding
several rallies), and the flights on either side are not one (a ``"break"`` event, which
joins nothing, like a hit)."""


@dataclass(frozen=True)
class Event:
    kind: str      # "bounce", "hit" or "break"
    index: int     # index of the point nearest the event (the first after a break)


def _velocity(t: np.ndarray, x: np.ndarray, half: int = 2) -> np.ndarray:
    """Central differences over +-half samples, shape like x."""
    n = len(t)
    v = np.zeros_like(x)
    i = np.arange(n)
    a, b = np.maximum(i - half, 0), np.minimum(i + half, n - 1)
    ok = b > a
    v[ok] = (x[b[ok]] - x[a[ok]]) / (t[b[ok]] - t[a[ok]])[:, None]
    return v


def find_events(t: np.ndarray, xyz: np.ndarray) -> list[Event]:
    """Bounces and hits along a track.

    Parameters
    ----------
    t : ndarray, shape (N,)
        Times (s), increasing.
    xyz : ndarray, shape (N, 3)
        Ball centres in the court frame (m).
    """
    t = np.asarray(t, float)
    xyz = np.asarray(xyz, float)
    if len(t) < 2 * MIN_SEGMENT_POINTS:
        return []
    v = _velocity(t, xyz)
    events: list[Event] = []
    z = xyz[:, 2]
    breaks = np.flatnonzero(np.diff(t) > BREAK_S) + 1
    for i in range(2, len(t) - 2):
        if np.any((breaks > i - 4) & (breaks <= i + 4)):
            continue    # the velocities there straddle a break in play
        if z[i] <= z[i - 1] and z[i] <= z[i + 1] and z[i] < BOUNCE_HEIGHT_M \
                and v[i - 2, 2] < 0 < v[i + 2, 2]:
            if not events or i - events[-1].index >= MIN_SEGMENT_POINTS:
                events.append(Event("bounce", i))
    for i in _gap_bounces(t, xyz):
        if all(abs(i - e.index) >= MIN_SEGMENT_POINTS for e in events):
            events.append(Event("bounce", i))
    vx = v[:, 0]
    for i in range(3, len(t) - 3):
        if np.sign(vx[i - 3]) != np.sign(vx[i + 3]) and abs(vx[i - 3]) > 2 and \
                abs(vx[i + 3]) > 2 and np.sign(vx[i]) != np.sign(vx[i - 1]):
            if all(abs(i - e.index) >= MIN_SEGMENT_POINTS for e in events):
                events.append(Event("hit", i))
    for i in breaks:
        if all(e.index != i for e in events):
            events.append(Event("break", int(i)))
    return sorted(events, key=lambda e: e.index)


def _ballistic_height(t: np.ndarray, z: np.ndarray, t_edge: float) -> tuple[float, float]:
    """Height and vertical velocity at ``t_edge`` of the flight ``z = z0 + vz (t - t_edge) -
    g (t - t_edge)^2 / 2`` fitted to the points by least squares (gravity known, drag
    neglected): over a handful of frames a two-point difference is all noise (3 mm of depth
    noise over 2 frames at 340 fps is 0.7 m/s)."""
    tau = t - t_edge
    a = np.column_stack([np.ones_like(tau), tau])
    (z0, vz), *_ = np.linalg.lstsq(a, z + 0.5 * GRAVITY * tau ** 2, rcond=None)
    return float(z0), float(vz)


def _gap_bounces(t: np.ndarray, xyz: np.ndarray) -> list[int]:
    """Indices of the first point after each gap the ball bounced in: it was going down at
    the last points before and up at the first after, and a ballistic extrapolation of each
    side reaches the ground within the gap (give or take two usual steps). Each side's
    height and vertical velocity at the gap come from a ballistic fit to its last (first)
    :data:`MIN_SEGMENT_POINTS` points (:func:`_ballistic_height`). A gap longer than
    :data:`BREAK_S` is a break in play, not a hidden bounce."""
    dt = np.diff(t)
    if dt.size == 0:
        return []
    usual = float(np.median(dt))
    n = MIN_SEGMENT_POINTS
    out = []
    for i in np.flatnonzero((dt > GAP_STEPS * usual) & (dt <= BREAK_S)):
        # enough points each side for a flight once split's guard has left two out
        a, b = i + 1 - n - 2, i + 1 + n + 2
        if a < 0 or b > len(t):
            continue
        before, after = slice(i + 1 - n, i + 1), slice(i + 1, i + 1 + n)
        z_in, vz_in = _ballistic_height(t[before], xyz[before, 2], t[i])
        z_out, vz_out = _ballistic_height(t[after], xyz[after, 2], t[i + 1])
        if not (vz_in < 0 < vz_out):
            continue
        z_in = max(z_in - BALL_RADIUS, 0.0)
        z_out = max(z_out - BALL_RADIUS, 0.0)
        down = (vz_in + np.sqrt(vz_in ** 2 + 2 * GRAVITY * z_in)) / GRAVITY
        up = (-vz_out + np.sqrt(vz_out ** 2 + 2 * GRAVITY * z_out)) / GRAVITY
        if max(down, up) <= dt[i] + 2 * usual:
            out.append(int(i + 1))
    return out


def split(t: np.ndarray, xyz: np.ndarray, events: list[Event], *, guard: int = 2
          ) -> list[tuple[int, int]]:
    """Index ranges ``[a, b)`` of the flight segments between events, leaving ``guard``
    points out on each side of an event (the ball is on the ground or the racket there)."""
    cuts = [e.index for e in events]
    bounds = [0, *cuts, len(t)]
    out = []
    for k in range(len(bounds) - 1):
        a = bounds[k] + (guard if k > 0 else 0)
        b = bounds[k + 1] - (guard if k + 1 < len(bounds) - 1 else 0)
        if b - a >= MIN_SEGMENT_POINTS:
            out.append((a, b))
        else:
            out.append((a, a))  # too short to fit; kept so indices stay aligned
    return out
