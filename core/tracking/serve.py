"""Is a rally's first flight a serve, and into which service box?

A serve is struck from behind a baseline, at the top of the server's reach (2.4-3.0 m for
most players), flat or downwards (a kick serve barely rises), and crosses the baseline's
plane fast (a second serve still travels at 25 m/s or more). No other shot does all three:
a groundstroke leaves the racket below 1.5 m and rising, a smash is hit downwards from
inside the court (followed back to the baseline it passes too high), and a lob that passes
2 m high over its own baseline is slow and rising steeply. The server stands on one side of
the centre mark and serves across the court, so the box is the one diagonally opposite: on
the other half, and on the other side of the centre service line. The box is found from
where the serve was struck, never from where it lands, so a serve into the wrong box is
called out of the right one (ITF Rules of Tennis, rules 9 and 10).

The flight is the rally's points up to its first bounce. The ball tossed before the serve
is slow: the flight starts where the ball first moves at :data:`MIN_SPEED_MPS` along the
ground. Its start (:data:`FIT_S` seconds of it) is fitted with a quadratic in time per
coordinate and followed back to the server's baseline; a flight first seen too far from
that baseline (:data:`SEEN_WITHIN_M`: cameras that cover one half see a serve from the other
end only once it has crossed the net) is not judged. Followed back from just past the net,
on the truth simulator's shots, the height at the baseline is within 0.4 m, and the
vertical speed within 2 m/s: serves cross at 2.3-3.0 m and -6 to +2 m/s, groundstrokes at
0.9-1.7 m, and lobs and high balls, which extrapolate higher, rise at 6 m/s or more.
"""

from __future__ import annotations

import numpy as np

from ..court.model import HALF_LENGTH_M
from .physics import BALL_RADIUS

MIN_HEIGHT_M = 2.0
"""The lowest a serve crosses its baseline's plane, m (contact at 2.4 m or more, hit
downwards from it) ..."""
MAX_HEIGHT_M = 3.4
"""... and the highest (the tallest players strike it at about 3.1 m): a smash hit downwards
inside the court, followed back to the baseline, passes higher."""
MIN_SPEED_MPS = 18.0
"""The slowest a serve crosses it horizontally, m/s."""
MAX_RISE_MPS = 4.0
"""The fastest a serve rises as it crosses it, m/s (a kick serve struck 8 degrees up at
28 m/s)."""
SEEN_WITHIN_M = 14.0
"""How far inside its baseline the flight must first be seen, m (the quadratic is followed
back at most this far: 2 m past the net)."""
FIT_S = 0.15
"""The start of the flight that is fitted, s."""
MIN_POINTS = 6
SPEED_SPAN_S = 0.015
"""The speed along the ground is measured over spans this long (5 frames at 340 fps) ..."""
FAST_FOR_S = 0.02
"""... and must hold for this long for the flight to have started."""
CENTRE_MARK_M = 0.1
"""A serve crossing its baseline nearer the centre mark than this, plus
:data:`CENTRE_MARK_PER_M` for every metre it was followed back, is not given a side (a wrong
box would turn a good serve into a fault)."""
CENTRE_MARK_PER_M = 0.02
LANDING_TOL_S = 0.1
"""How far from the bounce's time the flight's start, followed forward, may come down."""


def serve_box(t: np.ndarray, xyz: np.ndarray, bounce_t: float | None = None) -> str | None:
    """The service box a flight is served into, or None when it is not a serve.

    Parameters
    ----------
    t : ndarray, shape (N,)
        Times of the flight's points, s, increasing; the points up to (not including) its
        first bounce.
    xyz : ndarray, shape (N, 3)
        The points, court frame (x along the court, y across, z up), m.
    bounce_t : float, optional
        The time of the bounce the box would be called for: the flight followed forward
        must come down within :data:`LANDING_TOL_S` of it (a serve's own bounce, not a
        later one whose earlier bounce was missed).

    Returns
    -------
    str or None
        ``"near_left"``, ``"near_right"``, ``"far_left"`` or ``"far_right"``
        (:data:`~courtside.core.court.model.SERVE_BOXES`); None when the flight was not
        struck high, fast and flat or downwards from behind a baseline towards the other
        half, was first seen too far from the baseline to tell, crossed it too near the
        centre mark to tell the side, does not come down at ``bounce_t``, or has too few
        points.

    Raises
    ------
    ValueError
        ``t`` and ``xyz`` differ in length, or the times do not increase.
    """
    t = np.asarray(t, float)
    p = np.asarray(xyz, float).reshape(-1, 3)
    if len(t) != len(p):
        raise ValueError(f"t and xyz differ in length ({len(t)} and {len(p)})")
    ok = np.isfinite(t) & np.all(np.isfinite(p), axis=1)
    t, p = t[ok], p[ok]
    if np.any(np.diff(t) <= 0):
        raise ValueError("the flight's times must increase")
    first = fast_start(t, p)
    if first is None:
        return None
    t, p = t[first:], p[first:]
    if len(t) < MIN_POINTS:
        return None
    start = t <= t[0] + FIT_S
    if np.count_nonzero(start) < MIN_POINTS:
        start = np.arange(len(t)) < MIN_POINTS
    coef = np.polyfit(t[start] - t[0], p[start], 2)   # (3, 3): a t^2 + b t + c a coordinate
    end = -float(np.sign(coef[1, 0]))                 # the server's half: where it comes from
    x_base = end * HALF_LENGTH_M
    if end == 0.0 or end * p[0, 0] < HALF_LENGTH_M - SEEN_WITHIN_M:
        return None
    tau = _root(coef[:, 0], x_base, 0.0)             # back to the baseline's plane
    if tau is None:
        return None
    at = np.array([np.polyval(coef[:, k], tau) for k in range(3)])
    vel = np.array([np.polyval(np.polyder(coef[:, k]), tau) for k in range(3)])
    if not MIN_HEIGHT_M <= at[2] <= MAX_HEIGHT_M or -end * vel[0] < MIN_SPEED_MPS \
            or vel[2] > MAX_RISE_MPS:
        return None
    back = abs(p[0, 0] - x_base)                      # how far it was followed back
    if abs(at[1]) < CENTRE_MARK_M + CENTRE_MARK_PER_M * back:
        return None
    if bounce_t is not None:
        land = _root(coef[:, 2], BALL_RADIUS, float(bounce_t) - t[0])
        if land is None or abs(t[0] + land - float(bounce_t)) > LANDING_TOL_S:
            return None
    box_end = "near" if end > 0 else "far"
    box_side = "left" if at[1] < 0 else "right"       # across the centre mark from the server
    return f"{box_end}_{box_side}"


def fast_start(t: np.ndarray, xyz: np.ndarray) -> int | None:
    """The index from which a flight moves at :data:`MIN_SPEED_MPS` along the ground, over
    every span of :data:`SPEED_SPAN_S` for :data:`FAST_FOR_S` (a toss, or the ball bounced
    before the serve, is slow; the noise of single frames is not taken for speed); None
    when it never does. ``t`` increasing, shape (N,); ``xyz`` shape (N, 3)."""
    t = np.asarray(t, float)
    p = np.asarray(xyz, float)
    if len(t) < 2:
        return None
    j = np.searchsorted(t, t + SPEED_SPAN_S)
    ok = j < len(t)
    i = np.flatnonzero(ok)
    if not len(i):
        return None
    jj = j[i]
    speed = np.hypot(*(p[jj, :2] - p[i, :2]).T) / (t[jj] - t[i])
    fast = np.zeros(len(t), bool)
    fast[i] = speed >= MIN_SPEED_MPS
    # fast from i for FAST_FOR_S: no slow span starting before t[i] + FAST_FOR_S
    slow = np.cumsum(~fast)
    k = np.searchsorted(t, t + FAST_FOR_S, side="right")
    held = np.flatnonzero(fast & ok & (k <= len(t))
                          & (slow[np.minimum(k, len(t)) - 1] - slow == 0))
    return int(held[0]) if len(held) else None


def _root(coef: np.ndarray, value: float, tau0: float) -> float | None:
    """Where the quadratic ``coef`` (highest power first) reaches ``value``, by Newton
    from ``tau0``; None when it does not converge."""
    tau = tau0
    for _ in range(20):
        f = np.polyval(coef, tau) - value
        d = np.polyval(np.polyder(coef), tau)
        if abs(d) < 1e-9:
            return None
        step = f / d
        tau -= step
        if abs(step) < 1e-7:
            return float(tau)
    return None


AUTO = "auto"
"""``serve_box`` of the analyses: judge each rally's first bounce by :func:`serve_box`."""
GUARD_S = 0.025
"""The points this close before a bounce are left out of judging its flight (the touch)."""
HIT_AFTER_S = 0.05
"""A racket hit found this long after the flight started is another shot (the serve's own
contact is found where it starts)."""


def bounce_serve_boxes(serve: str | None, t: np.ndarray, xyz: np.ndarray, events,
                       bounce_t) -> list[str | None]:
    """The service box each bounce is called against.

    Parameters
    ----------
    serve : str or None
        None: no serve; a box name: the first bounce is a serve's, into that box
        (``courtside track --serve-box``); :data:`AUTO`: in the track and in each rally
        after a break in play (a ``"break"`` event), the flight into each bounce in turn
        is judged by :func:`serve_flight_box` until one moved fast: bounces before it
        (the server bouncing the ball) get none, and it gets its box if it was a serve.
    t : ndarray, shape (N,)
    xyz : ndarray, shape (N, 3)
        The track's points, court frame; ``t`` increasing.
    events : sequence of Event
        :func:`~courtside.core.tracking.segments.find_events` of the track.
    bounce_t : sequence of float
        The bounces' touch times, increasing.

    Returns
    -------
    list of (str or None), one per bounce
    """
    bounce_t = [float(b) for b in bounce_t]
    if serve != AUTO:
        return [serve if k == 0 else None for k in range(len(bounce_t))]
    t = np.asarray(t, float)
    xyz = np.asarray(xyz, float).reshape(-1, 3)
    out: list[str | None] = [None] * len(bounce_t)
    if not len(t):
        return out
    starts = [float(t[0])] + [float(t[e.index]) for e in events if e.kind == "break"]
    hits = [float(t[e.index]) for e in events if e.kind == "hit"]
    ends = starts[1:] + [np.inf]
    for since, until in zip(starts, ends, strict=True):
        prev = since
        for k, tb in enumerate(bounce_t):
            if not since <= tb < until:
                continue
            decided, box = serve_flight_box(t, xyz, prev, tb, hits)
            prev = tb
            if decided:
                out[k] = box
                break
    return out


def serve_flight_box(t: np.ndarray, xyz: np.ndarray, since: float, bounce_t: float,
                     hits=()) -> tuple[bool, str | None]:
    """Judge the flight into the bounce at ``bounce_t`` (the points from ``since`` to just
    before it): ``(False, None)`` when it never moved fast (a ball bounced before the
    serve: judge the next flight), else ``(True, box or None)`` (:func:`serve_box`; None
    also when a racket ``hits`` it on the way, times in s)."""
    m = (t >= since) & (t < bounce_t - GUARD_S)
    tf, pf = t[m], xyz[m]
    first = fast_start(tf, pf)
    if first is None:
        return False, None
    if any(tf[first] + HIT_AFTER_S < h < bounce_t - GUARD_S for h in hits):
        return True, None
    return True, serve_box(tf, pf, bounce_t)
