"""Locate a bounce from the fitted flights before and after it.

The bounce point is where a fitted flight's centre reaches ``z = radius``. Incoming and
outgoing fits (:mod:`courtside.core.tracking.trajectory_fit`) each give one estimate (the
outgoing one extrapolated backwards); :func:`bounce_point` merges them by inverse-covariance
weighting. The rigid-ball model has an instantaneous bounce; a real ball skids a few
centimetres during its ~4 ms contact, so the two estimates bracket the footprint and their
disagreement is reported.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .trajectory_fit import GroundContact, SegmentFit


@dataclass(frozen=True)
class BounceEstimate:
    """A bounce located from the flights before and after it.

    Attributes
    ----------
    t : float
        Contact time, s.
    xy : ndarray, shape (2,)
        Ball centre x, y at the contact, m (the footprint's centre).
    cov_xy : ndarray, shape (2, 2)
        Covariance of ``xy``, m^2.
    incoming, outgoing : GroundContact or None
        The two estimates that were merged.
    mahalanobis : float
        Distance between the two estimates in units of their combined sigma (NaN with one).
    """

    t: float
    xy: np.ndarray
    cov_xy: np.ndarray
    incoming: GroundContact | None = None
    outgoing: GroundContact | None = None
    mahalanobis: float = float("nan")

    @property
    def sigma_m(self) -> np.ndarray:
        """Standard deviations of x and y, m, shape (2,)."""
        return np.sqrt(np.diag(self.cov_xy))


def bounce_point(
    incoming: SegmentFit | None,
    outgoing: SegmentFit | None,
    radius: float | None = None,
) -> BounceEstimate:
    """Locate a bounce from the fitted flights before and after it.

    Each fit is followed to where the ball's centre is at ``z = radius`` (the incoming one
    forward, the outgoing one backward); the two contacts are merged by inverse-covariance
    weighting, ``C = (C_in^-1 + C_out^-1)^-1``, ``xy = C (C_in^-1 xy_in + C_out^-1 xy_out)``,
    and likewise the times with their variances.

    Parameters
    ----------
    incoming, outgoing : SegmentFit or None
        The flights before and after the bounce; one may be missing.
    radius : float, optional
        Ball radius, m (the fits' ``params.radius`` by default).

    Returns
    -------
    BounceEstimate

    Raises
    ------
    ValueError
        When neither flight reaches the ground.
    """
    c_in = incoming.ground_contact(radius, side="after") if incoming is not None else None
    c_out = outgoing.ground_contact(radius, side="before") if outgoing is not None else None
    contacts = [c for c in (c_in, c_out) if c is not None]
    if not contacts:
        raise ValueError("neither flight reaches the ground: no bounce to locate")
    if len(contacts) == 1:
        c = contacts[0]
        return BounceEstimate(c.t, c.xy, c.cov_xy, c_in, c_out)
    infos = [np.linalg.inv(c.cov_xy + 1e-18 * np.eye(2)) for c in contacts]
    cov = np.linalg.inv(infos[0] + infos[1])
    xy = cov @ (infos[0] @ contacts[0].xy + infos[1] @ contacts[1].xy)
    wt = np.array([1.0 / max(c.var_t, 1e-18) for c in contacts])
    t_c = float(np.sum(wt * np.array([c.t for c in contacts])) / np.sum(wt))
    d = contacts[0].xy - contacts[1].xy
    maha = float(np.sqrt(d @ np.linalg.solve(contacts[0].cov_xy + contacts[1].cov_xy, d)))
    return BounceEstimate(t_c, xy, cov, c_in, c_out, maha)
