"""Fit the intensity profile across a painted line: both edges, the blur and three levels.

Across a line the image is, to a good approximation, a box of paint between two edges
``e1 < e2`` blurred by a Gaussian of std ``sigma``, over a background that may differ on
the two sides (the court's colour often changes at a boundary line's outer edge)::

    I(s) = b1 (1 - F1) + p (F1 - F2) + b2 F2,     Fk = Phi((s - ek) / sigma)

The levels ``b1, p, b2`` enter linearly: for given ``(e1, e2, sigma)`` they are solved in
closed form, and Gauss-Newton runs over the three others only (variable projection, Golub
and Pereyra 1973). Every profile is fitted at once (vectorized over the samples).
"""

from __future__ import annotations

import numpy as np
from scipy.special import ndtr

_ITERATIONS = 5
_MAX_STEP_PX = 0.5
_FIT_STEP_PX = 0.5      # the profile is fitted at this spacing
_WINDOW_PX = 30.0       # and over at most this length


def _levels_and_residual(prof: np.ndarray, mask: np.ndarray, s: np.ndarray,
                         theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Residuals (M, S) (zero outside the mask) and levels (M, 3) for ``theta`` (M, 3)."""
    e1, e2, sig = theta[:, 0:1], theta[:, 1:2], np.exp(theta[:, 2:3])
    F1 = ndtr((s - e1) / sig)
    F2 = ndtr((s - e2) / sig)
    B = np.stack([1.0 - F1, F1 - F2, F2], axis=2) * mask[..., None]     # (M, S, 3)
    Bt = B.transpose(0, 2, 1)
    A = Bt @ B + 1e-9 * np.eye(3)
    rhs = Bt @ (prof * mask)[..., None]
    c = np.linalg.solve(A, rhs)[..., 0]
    r = (prof - (B @ c[..., None])[..., 0]) * mask
    return r, c


def fit_line_profiles(prof: np.ndarray, s: np.ndarray, edge: np.ndarray, width_px: np.ndarray,
                      *, blur_px: float = 1.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Refine the near edge of each profile by fitting the line across it.

    Parameters
    ----------
    prof : ndarray, shape (M, S)
        Intensity along each sample's normal (pointing from the court into the paint),
        sampled at ``s``.
    s : ndarray, shape (S,)
        Positions along the normal, pixels, evenly spaced (the fit uses every sample
        about 0.5 px apart).
    edge : ndarray, shape (M,)
        The first estimate of the near edge (court to paint), pixels along the normal.
    width_px : ndarray, shape (M,)
        The expected width of the line in the image along the normal.
    blur_px : float
        The starting blur.

    Returns
    -------
    edge : ndarray, shape (M,)
        The refined near edge.
    far_edge : ndarray, shape (M,)
    ok : ndarray of bool, shape (M,)
        Converged, with the paint brighter than both sides and the edges in order; where
        not, ``edge`` is the first estimate.
    """
    M = len(edge)
    w = np.maximum(width_px, 1.0)
    theta = np.column_stack([edge, edge + w, np.full(M, np.log(blur_px))])
    lo = edge - 2.5 - 2.0 * blur_px
    hi = edge + w + 2.5 + 2.0 * blur_px
    # each profile cropped to one window of _WINDOW_PX from lo, sampled every _FIT_STEP_PX
    step = s[1] - s[0]
    every = max(round(float(_FIT_STEP_PX / step)), 1)
    n = int(np.ceil(min(float(np.max(hi - lo, initial=0.0)), _WINDOW_PX) / (step * every))) + 1
    first = np.clip(np.floor((lo - s[0]) / step).astype(int), 0, len(s) - 1)
    cols = np.minimum(first[:, None] + every * np.arange(n)[None, :], len(s) - 1)
    rows = np.arange(M)[:, None]
    prof, s = prof[rows, cols], s[cols]                               # (M, n) each
    mask = ((s >= lo[:, None]) & (s <= hi[:, None])).astype(float)
    steps = np.array([0.02, 0.02, 0.02])
    r, c = _levels_and_residual(prof, mask, s, theta)
    cost = np.sum(r * r, axis=1)
    for _ in range(_ITERATIONS):
        J = np.empty(r.shape + (3,))
        for k in range(3):
            d = np.zeros(3)
            d[k] = steps[k]
            rk, _ = _levels_and_residual(prof, mask, s, theta + d)
            J[..., k] = (rk - r) / steps[k]
        Jt = J.transpose(0, 2, 1)
        H = Jt @ J + 1e-6 * np.eye(3)
        delta = -np.linalg.solve(H, Jt @ r[..., None])[..., 0]
        delta[:, :2] = np.clip(delta[:, :2], -_MAX_STEP_PX, _MAX_STEP_PX)
        delta[:, 2] = np.clip(delta[:, 2], -0.5, 0.5)
        trial = theta + delta
        r_new, c_new = _levels_and_residual(prof, mask, s, trial)
        cost_new = np.sum(r_new * r_new, axis=1)
        better = cost_new < cost
        theta = np.where(better[:, None], trial, theta)
        r = np.where(better[:, None], r_new, r)
        c = np.where(better[:, None], c_new, c)
        cost = np.where(better, cost_new, cost)
    b1, p, b2 = c[:, 0], c[:, 1], c[:, 2]
    ok = (p > np.maximum(b1, b2) + 8.0) & (theta[:, 1] - theta[:, 0] > 0.3) & \
        (np.abs(theta[:, 0] - edge) < 1.5) & (np.exp(theta[:, 2]) < 4.0)
    return np.where(ok, theta[:, 0], edge), theta[:, 1], ok
