"""The line call: IN or OUT, the signed margin and how sure the call is.

The ball is judged by its contact footprint, not its centre: a ball touching any part of a
line is IN. The footprint is the contact patch of the compressed ball, from a linear-spring
model of the ball (H. Brody, R. Cross, C. Lindsey, *The Physics and Technology of Tennis*,
2002, ch. 2; stiffness about 30 kN/m for a ball at a normal impact): the largest compression
is ``delta = v_n * sqrt(m / k)`` for a normal impact speed ``v_n``, and the patch radius the
chord of the undeformed sphere at that depth, ``a = sqrt(2 R delta - delta^2)``. At 10 m/s
that is 14 mm of compression and a 27 mm patch, of the size that slow-motion footage of
bounces shows. ``contact_radius_m`` in :func:`call_bounce` overrides the model.

The margin is the signed distance in metres from the footprint to the outside edge of the
nearest relevant line, positive inside the court (docs/design.md). Its uncertainty is the bounce
point's covariance projected on that line's normal; the confidence is the probability that
the call is right under a Gaussian error, ``Phi(|margin| / sigma)``.
"""

from __future__ import annotations

from dataclasses import dataclass
from math import erf, sqrt

import numpy as np

from ..court.model import signed_margin
from .physics import BallParams

BALL_STIFFNESS_N_PER_M = 30_000.0


@dataclass(frozen=True)
class LineCall:
    call: str            # "IN" or "OUT"
    line: str
    margin_m: float
    sigma_m: float       # uncertainty of the margin, along the line's normal
    confidence: float    # probability the call is right
    contact_radius_m: float

    @property
    def too_close_to_call(self) -> bool:
        """|margin| under 2 sigma: the call stands but should be reviewed."""
        return abs(self.margin_m) < 2.0 * self.sigma_m


def contact_radius(normal_speed_mps: float, params: BallParams | None = None,
                   stiffness: float = BALL_STIFFNESS_N_PER_M) -> float:
    """Radius of the contact patch (m) for a normal impact speed (m/s), see the module."""
    p = params or BallParams()
    delta = min(abs(normal_speed_mps) * sqrt(p.mass / stiffness), p.radius)
    return float(np.sqrt(max(2.0 * p.radius * delta - delta * delta, 0.0)))


def line_normal(line: str) -> np.ndarray:
    """Unit normal (court frame, on the ground) of a line by its name."""
    if "baseline" in line or (line.endswith("service_line") and "centre" not in line):
        return np.array([1.0, 0.0])
    return np.array([0.0, 1.0])


def call_bounce(xy: np.ndarray, cov_xy: np.ndarray, *, normal_speed_mps: float,
                line_set: str = "singles", serve_box: str | None = None,
                contact_radius_m: float | None = None) -> LineCall:
    """Call one bounce.

    Parameters
    ----------
    xy : ndarray, shape (2,)
        Ball centre at contact, court frame (m).
    cov_xy : ndarray, shape (2, 2)
        Its covariance (m^2).
    normal_speed_mps : float
        Incoming vertical speed, for the footprint.
    line_set : {"singles", "doubles"}
    serve_box : str, optional
        ``"near_left"`` ... for a serve.
    """
    r = contact_radius(normal_speed_mps) if contact_radius_m is None else float(contact_radius_m)
    margin, line = signed_margin(np.asarray(xy, float), line_set, serve_box=serve_box,
                                 footprint_radius_m=r)
    n = line_normal(line)
    sigma = float(np.sqrt(max(n @ np.asarray(cov_xy, float) @ n, 1e-12)))
    confidence = 0.5 * (1.0 + erf(abs(margin) / (sigma * sqrt(2.0))))
    return LineCall("IN" if margin >= 0 else "OUT", line, float(margin), sigma,
                    float(confidence), r)
