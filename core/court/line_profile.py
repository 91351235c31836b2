"""Fit the intensity profile across a painted line: both edges, the blur and three levels.

Across a line the image is, to a good approximation, a box of paint between two edges
``e1 < e2`` blurred by a Gaussian of std ``sigma``, over a background that may differ on
the two sides (the court's colour often changes at a boundary line's outer edge)::

    I(s) = b1 (1 - F1) + p (F1 - F2) + b2 F2,     Fk = Phi((s - ek) / sigma)

The levels ``b1, p, b2`` enter linearly: for given ``(e1, e2, sigma)`` they are solved in
closed form, and Gauss-Newton runs over the three others only (variable projection, Golub
and Pereyra 1973), with the exact Jacobian of the projected residual in closed form
(:meth:`_Profiles.jacobian`). Every profile is fitted at once (vectorized over the samples).
"""

from __future__ import annotations

import numpy as np
from scipy.special import ndtr

_ITERATIONS = 5
_MAX_STEP_PX = 0.5
_FIT_STEP_PX = 0.5      # the profile is fitted at this spacing
_WINDOW_PX = 30.0       # and over at most this length
_INV_SQRT_2PI = 1.0 / np.sqrt(2.0 * np.pi)


class _Profiles:
    """The model at ``theta`` (M, 3): residuals ``r`` (M, S), zero outside the mask, the
    levels ``c`` (M, 3) solved in closed form, and what the Jacobian needs. The basis
    ``B = (1 - F1, F1 - F2, F2)`` is stored as shape (3, M, S)."""

    def __init__(self, prof: np.ndarray, mask: np.ndarray, s: np.ndarray, theta: np.ndarray):
        sig = np.exp(theta[:, 2:3])
        self.z1 = (s - theta[:, 0:1]) / sig
        self.z2 = (s - theta[:, 1:2]) / sig
        self.sig = sig
        F1, F2 = ndtr(self.z1), ndtr(self.z2)
        self.B = np.stack([1.0 - F1, F1 - F2, F2]) * mask
        self.A_inv = _inverse_sym3(np.einsum("ims,jms->mij", self.B, self.B)
                                   + 1e-9 * np.eye(3))
        self.c = np.einsum("mij,jms,ms->mi", self.A_inv, self.B, prof, optimize=True)
        self.r = (prof - np.einsum("ims,mi->ms", self.B, self.c)) * mask
        self.cost = np.sum(self.r * self.r, axis=1)

    def jacobian(self, mask: np.ndarray) -> np.ndarray:
        """``d r / d (e1, e2, log sigma)`` of the projected residual, shape (M, S, 3).

        The exact derivative of variable projection (Golub and Pereyra 1973), with the
        levels re-solved at every ``theta``::

            dr/dtheta_k = -(I - B A^-1 B^T) D_k c - B A^-1 D_k^T r,     D_k = dB/dtheta_k,

        where ``dFk/dek = -phi(zk) / sigma`` and ``dFk/dlog sigma = -phi(zk) zk``: the
        columns of ``D_k`` are ``(g1, -g1, 0)`` for ``e1``, ``(0, g2, -g2)`` for ``e2`` and
        ``(h1, h2 - h1, -h2)`` for ``log sigma``, with ``gk = phi(zk) / sigma`` and
        ``hk = phi(zk) zk``.
        """
        phi1 = _INV_SQRT_2PI * np.exp(-0.5 * self.z1 * self.z1) * mask
        phi2 = _INV_SQRT_2PI * np.exp(-0.5 * self.z2 * self.z2) * mask
        g1, g2 = phi1 / self.sig, phi2 / self.sig
        h1, h2 = phi1 * self.z1, phi2 * self.z2
        c0, c1, c2 = (self.c[:, k:k + 1] for k in range(3))
        r = self.r

        def dot(x: np.ndarray) -> np.ndarray:
            return np.sum(x * r, axis=1)

        q1, q2, q3, q4 = dot(g1), dot(g2), dot(h1), dot(h2)
        zero = np.zeros_like(q1)
        v = (g1 * (c0 - c1), g2 * (c1 - c2), h1 * (c0 - c1) + h2 * (c1 - c2))   # D_k c
        Dtr = (np.stack([q1, -q1, zero], 1), np.stack([zero, q2, -q2], 1),
               np.stack([q3, q4 - q3, -q4], 1))                                  # D_k^T r
        J = np.empty(r.shape + (3,))
        for k in range(3):
            Btv = np.einsum("ims,ms->mi", self.B, v[k])
            back = np.einsum("mij,mj->mi", self.A_inv, Btv - Dtr[k])
            J[..., k] = np.einsum("ims,mi->ms", self.B, back) - v[k]
        return J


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
    fit = _Profiles(prof, mask, s, theta)
    damping = 1e-6 * np.eye(3)
    for _ in range(_ITERATIONS):
        J = fit.jacobian(mask)
        Jt = J.transpose(0, 2, 1)
        delta = -np.linalg.solve(Jt @ J + damping, Jt @ fit.r[..., None])[..., 0]
        delta[:, :2] = np.clip(delta[:, :2], -_MAX_STEP_PX, _MAX_STEP_PX)
        delta[:, 2] = np.clip(delta[:, 2], -0.5, 0.5)
        trial = _Profiles(prof, mask, s, theta + delta)
        better = trial.cost < fit.cost
        theta = np.where(better[:, None], theta + delta, theta)
        fit = _merge(better, trial, fit)
    c = fit.c
    b1, p, b2 = c[:, 0], c[:, 1], c[:, 2]
    ok = (p > np.maximum(b1, b2) + 8.0) & (theta[:, 1] - theta[:, 0] > 0.3) & \
        (np.abs(theta[:, 0] - edge) < 1.5) & (np.exp(theta[:, 2]) < 4.0)
    return np.where(ok, theta[:, 0], edge), theta[:, 1], ok


def _merge(take: np.ndarray, new: _Profiles, old: _Profiles) -> _Profiles:
    """``new`` where ``take`` (M,), ``old`` elsewhere, in place of ``old``."""
    for name in ("z1", "z2", "sig", "A_inv", "c", "r", "cost"):
        a = getattr(new, name)
        setattr(old, name, np.where(take.reshape((-1,) + (1,) * (a.ndim - 1)), a,
                                    getattr(old, name)))
    old.B = np.where(take[None, :, None], new.B, old.B)
    return old


def _inverse_sym3(A: np.ndarray) -> np.ndarray:
    """Inverses of symmetric 3x3 matrices, shape (M, 3, 3), by their adjugates."""
    a, b, c = A[:, 0, 0], A[:, 0, 1], A[:, 0, 2]
    d, e, f = A[:, 1, 1], A[:, 1, 2], A[:, 2, 2]
    c00, c01, c02 = d * f - e * e, c * e - b * f, b * e - c * d
    c11, c12, c22 = a * f - c * c, b * c - a * e, a * d - b * b
    det = a * c00 + b * c01 + c * c02
    out = np.stack([c00, c01, c02, c01, c11, c12, c02, c12, c22], axis=1).reshape(-1, 3, 3)
    return out / det[:, None, None]
