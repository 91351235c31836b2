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


def serve_box(t: np.ndarray, xyz: np.ndarray) -> str | None:
    """The service box a flight is served into, or None when it is not a serve.

    Parameters
    ----------
    t : ndarray, shape (N,)
        Times of the flight's points, s, increasing; the points up to (not including) its
        first bounce.
    xyz : ndarray, shape (N, 3)
        The points, court frame (x along the court, y across, z up), m.

    Returns
    -------
    str or None
        ``"near_left"``, ``"near_right"``, ``"far_left"`` or ``"far_right"``
        (:data:`~courtside.core.court.model.SERVE_BOXES`); None when the flight was not
        struck high, fast and flat or downwards from behind a baseline towards the other
        half, was first seen too far from the baseline to tell, or has too few points.
    """
    t = np.asarray(t, float)
    p = np.asarray(xyz, float).reshape(-1, 3)
    if len(t) != len(p):
        raise ValueError(f"t and xyz differ in length ({len(t)} and {len(p)})")
    ok = np.isfinite(t) & np.all(np.isfinite(p), axis=1)
    t, p = t[ok], p[ok]
    if len(t) < MIN_POINTS:
        return None
    # skip the toss: from the first of three points in a row moving fast along the ground
    dt = np.maximum(np.diff(t), 1e-9)
    fast = np.hypot(*(np.diff(p[:, :2], axis=0) / dt[:, None]).T) >= MIN_SPEED_MPS
    runs = np.flatnonzero(fast[:-2] & fast[1:-1] & fast[2:]) if len(fast) >= 3 else []
    if not len(runs):
        return None
    t, p = t[runs[0]:], p[runs[0]:]
    if len(t) < MIN_POINTS:
        return None
    start = t <= t[0] + FIT_S
    if np.count_nonzero(start) < MIN_POINTS:
        start = np.arange(len(t)) < MIN_POINTS
    ts = t[start] - t[0]
    coef = np.polyfit(ts, p[start], 2)            # (3, 3): a t^2 + b t + c per coordinate
    end = -float(np.sign(coef[1, 0]))             # the server's half: where it comes from
    x_base = end * HALF_LENGTH_M
    if end == 0.0 or end * p[0, 0] < HALF_LENGTH_M - SEEN_WITHIN_M:
        return None
    # back along x(t) to the baseline's plane (Newton from the line through the start)
    tau = 0.0
    for _ in range(8):
        x = np.polyval(coef[:, 0], tau)
        vx = np.polyval(np.polyder(coef[:, 0]), tau)
        if abs(vx) < 1e-6:
            return None
        step = (x - x_base) / vx
        tau -= step
        if abs(step) < 1e-6:
            break
    at = np.array([np.polyval(coef[:, k], tau) for k in range(3)])
    vel = np.array([np.polyval(np.polyder(coef[:, k]), tau) for k in range(3)])
    towards_net = -end * vel[0]
    if not MIN_HEIGHT_M <= at[2] <= MAX_HEIGHT_M or towards_net < MIN_SPEED_MPS \
            or vel[2] > MAX_RISE_MPS:
        return None
    box_end = "near" if end > 0 else "far"
    box_side = "left" if at[1] < 0 else "right"   # across the centre mark from the server
    return f"{box_end}_{box_side}"


AUTO = "auto"
"""``serve_box`` of the analyses: judge each rally's first bounce by :func:`serve_box`."""
GUARD_S = 0.025
"""The points this close before a bounce are left out of judging its flight (the touch)."""


def bounce_serve_boxes(serve: str | None, t: np.ndarray, xyz: np.ndarray, events,
                       bounce_t) -> list[str | None]:
    """The service box each bounce is called against.

    Parameters
    ----------
    serve : str or None
        None: no serve; a box name: the first bounce is a serve's, into that box
        (``courtside track --serve-box``); :data:`AUTO`: the first bounce of the track and
        of each rally after a break in play (a ``"break"`` event) is judged by
        :func:`serve_box` on the points since the start or the break.
    t : ndarray, shape (N,)
    xyz : ndarray, shape (N, 3)
        The track's points, court frame.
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
    starts = [float(t[0])] + [float(t[e.index]) for e in events if e.kind == "break"] \
        if len(t) else []
    out: list[str | None] = []
    for k, tb in enumerate(bounce_t):
        since = max((s for s in starts if s <= tb), default=None)
        first = since is not None and all(b < since for b in bounce_t[:k])
        if not first:
            out.append(None)
            continue
        m = (t >= since) & (t < tb - GUARD_S)
        out.append(serve_box(t[m], np.asarray(xyz, float)[m]))
    return out
