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

from ..court.model import signed_margin, signed_margins
from .physics import BallParams

BALL_STIFFNESS_N_PER_M = 30_000.0
STIFFNESS_REL_SIGMA = 0.2
"""Relative spread of a ball's stiffness (new and worn balls, temperature: ITF's deformation
limits allow about this much)."""


@dataclass(frozen=True)
class LineCall:
    call: str            # "IN" or "OUT"
    line: str
    margin_m: float
    sigma_m: float       # uncertainty of the margin, along the line's normal
    confidence: float    # probability the call is right
    contact_radius_m: float
    serve_box: str | None = None   # the service box it was called against (a serve's)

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
                    float(confidence), r, serve_box)


def footprint_patches(xy_touch: np.ndarray, xy_lift: np.ndarray, normal_speed_mps: float, *,
                      samples: int = 21, stiffness_scale: float = 1.0,
                      delta_max_m: float | None = None
                      ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The contact patches of a ball whose centre moves from ``xy_touch`` to ``xy_lift``
    while it is on the court: at the fraction ``s`` of the contact the compression of the
    linear-spring ball (see the module) is ``delta_max sin(pi s)``, the patch its chord,
    centred under the ball's centre, taken to move uniformly.

    ``delta_max_m``, when given, is the deepest compression itself (instead of the one the
    normal speed gives).

    Returns
    -------
    s : ndarray, shape (S,)
        Fractions of the contact.
    centres : ndarray, shape (S, 2)
    radii : ndarray, shape (S,)
    """
    p = BallParams()
    k = BALL_STIFFNESS_N_PER_M * stiffness_scale
    delta_max = min(abs(normal_speed_mps) * sqrt(p.mass / k), p.radius) \
        if delta_max_m is None else float(delta_max_m)
    s = np.linspace(0.0, 1.0, samples)
    delta = delta_max * np.sin(np.pi * s)
    radii = np.sqrt(np.maximum(2.0 * p.radius * delta - delta * delta, 0.0))
    a, b = np.asarray(xy_touch, float), np.asarray(xy_lift, float)
    return s, a[None] + s[:, None] * (b - a)[None], radii


def call_skidding_bounce(xy_touch: np.ndarray, xy_lift: np.ndarray, cov: np.ndarray, *,
                         normal_speed_mps: float, line_set: str = "singles",
                         serve_box: str | None = None, samples: int = 21) -> LineCall:
    """Call a bounce whose centre moved from ``xy_touch`` to ``xy_lift`` while the ball was on
    the court (it skids a few centimetres in its ~4 ms contact).

    The footprint is the union of the contact patches along the way
    (:func:`footprint_patches`). A ball is IN when any part of the footprint is, so the
    margin is the largest margin of the patches. Its variance is that of the deciding
    patch's centre, from the joint covariance of the two ends, projected on the line's
    normal, plus that of the patch's radius under the ball's stiffness
    (:data:`STIFFNESS_REL_SIGMA`).

    Parameters
    ----------
    xy_touch, xy_lift : ndarray, shape (2,)
        Ball centre at the first touch and at lift-off, m.
    cov : ndarray, shape (4, 4)
        Joint covariance of ``(xy_touch, xy_lift)``, m^2.
    normal_speed_mps : float
        Incoming vertical speed, for the compression.
    samples : int
        Patches sampled along the contact.
    """
    s, centres, radii = footprint_patches(xy_touch, xy_lift, normal_speed_mps,
                                          samples=samples)
    margins, lines = signed_margins(centres, line_set, serve_box=serve_box,
                                    footprint_radius_m=radii)
    i = int(np.argmax(margins))
    margin, line, sk = float(margins[i]), lines[i], float(s[i])
    n = line_normal(line)
    w = np.concatenate([(1.0 - sk) * n, sk * n])   # d margin / d (xy_touch, xy_lift)
    # The patch's size is as uncertain as the ball's stiffness; the compression goes as
    # k^-1/2.
    r_hi_lo = [footprint_patches(xy_touch, xy_lift, normal_speed_mps, samples=samples,
                                 stiffness_scale=1.0 + f * STIFFNESS_REL_SIGMA)[2][i]
               for f in (-1.0, 1.0)]
    var_r = (0.5 * float(r_hi_lo[0] - r_hi_lo[1])) ** 2
    sigma = float(np.sqrt(max(w @ np.asarray(cov, float) @ w + var_r, 1e-12)))
    confidence = 0.5 * (1.0 + erf(abs(margin) / (sigma * sqrt(2.0))))
    return LineCall("IN" if margin >= 0 else "OUT", line, margin, sigma, float(confidence),
                    float(radii.max()), serve_box)
