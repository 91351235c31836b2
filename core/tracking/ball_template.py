"""The ball's sub-pixel centre by fitting a motion-blurred disc to its coverage map.

A centroid of the coverage weighs every pixel of the window by its distance from the
centre, so the noise of the pixels well inside or well outside the ball, which carry no
information on where it is, moves the centre as much as the edge pixels' do. Fitting a
model of the image instead weighs each pixel by how much the model changes there, which is
at the edge: for small spots a fitted model is the more precise estimator (Cheezum, Walker
and Guilford, "Quantitative comparison of algorithms for tracking single fluorescent
particles", Biophys. J. 81, 2001). On compressed video, where the codec's errors spread over
the blocks round the ball, it also ignores most of them.

The model: a ball of radius ``r`` moving uniformly by ``L`` pixels along the direction
``theta`` during the exposure covers a pixel by the mean of ``K`` discs spaced along that
segment (``K`` grows with ``L``), each with a logistic edge of width ``s`` (the lens's blur
and the pixel's area), times an amplitude ``A`` (the coverage's scale is read from the
ball's own colour, not exactly 1):

    a(x) = A / K sum_k sigma(1.702 (r - |x - c - o_k L d|) / s),   d = (cos theta, sin theta)

with ``o_k`` evenly spaced in ``(-1/2, 1/2)``. The model is symmetric about ``c``, so for a
streak ``c`` is the mid-exposure position, as the centroid's is. The seven parameters are
fitted by Levenberg-Marquardt with the analytic Jacobian, from the centroid and the
coverage's second moments (a disc of radius ``r`` has ``r^2 / 4`` along each axis, a segment
of length ``L`` adds ``L^2 / 12`` along it). ``K = ceil(L) + 1`` from the starting length (at
most :data:`MAX_DISCS`); a ball that hardly moved (``L <= 0.5``) is one disc, and its
``L`` and ``theta`` are held (five parameters).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.special import expit

_LOGISTIC = 1.702     # the logistic of 1.702 z is within 0.01 of the normal CDF of z
_MAX_ITERATIONS = 6
_STEP_DONE_PX = 1e-3    # a tenth of the centre's error on lossless frames
_MAX_MOVE_PX = 1.5    # a fit further than this from the centroid is not believed
N_PARAMETERS = 7      # u, v, r, L, theta, A, s
MAX_DISCS = 12        # a longer streak is fitted with discs more than a pixel apart


def _model(p: np.ndarray, xs: np.ndarray, ys: np.ndarray, offsets: np.ndarray
           ) -> tuple[np.ndarray, np.ndarray]:
    """The coverage model at pixels ``(xs, ys)`` (each shape (N,)) and its Jacobian (N, 7).

    Written for few, whole-array operations: a fit is some 80 pixels, where numpy's cost
    is per call."""
    u, v, r, length, theta, amp, s = p.tolist()
    c, sn = math.cos(theta), math.sin(theta)
    k = offsets.size
    dx = xs - (u + offsets[:, None] * (length * c))     # (K, N)
    dy = ys - (v + offsets[:, None] * (length * sn))
    rho = np.hypot(dx, dy) + 1e-9
    inside = r - rho
    f = expit(inside * (_LOGISTIC / s))
    df = f * (1.0 - f)
    df *= amp * _LOGISTIC / (k * s)                   # d model / d (r - rho), per disc
    q = df / rho
    pu = q * dx
    pv = q * dy
    jac = np.empty((N_PARAMETERS, xs.size))
    jac[0] = pu.sum(0)
    jac[1] = pv.sum(0)
    jac[2] = df.sum(0)
    if k > 1:
        jac[3] = offsets @ (pu * c + pv * sn)
        jac[4] = offsets @ (pv * c - pu * sn)
        jac[4] *= length
    else:
        jac[3] = jac[4] = 0.0
    fs = f.sum(0)
    jac[5] = fs / k
    jac[6] = (df * inside).sum(0) / -s
    return (amp / k) * fs, jac.T


def _start(xs: np.ndarray, ys: np.ndarray, a: np.ndarray, centre: tuple[float, float]
           ) -> np.ndarray:
    """Starting parameters from the coverage's second moments about ``centre``."""
    w = np.clip(a, 0.0, None)
    total = float(w.sum())
    dx, dy = xs - centre[0], ys - centre[1]
    mu20, mu02, mu11 = (float(w @ (dx * dx)) / total, float(w @ (dy * dy)) / total,
                        float(w @ (dx * dy)) / total)
    theta = 0.5 * math.atan2(2.0 * mu11, mu20 - mu02)
    half = 0.5 * (mu20 + mu02)
    dev = math.sqrt(max(0.25 * (mu20 - mu02) ** 2 + mu11 * mu11, 0.0))
    r = max(2.0 * math.sqrt(max(half - dev, 0.1)), 0.8)
    length = math.sqrt(max(12.0 * (half + dev - 0.25 * r * r), 0.0))
    return np.array([centre[0], centre[1], r, length, theta, 1.0, 0.6])


def fit_ball_centre(coverage: np.ndarray, mask: np.ndarray, centre: tuple[float, float]
                    ) -> tuple[float, float]:
    """The centre of the motion-blurred disc that best explains a coverage map.

    Parameters
    ----------
    coverage : ndarray, shape (h, w)
        Each pixel's coverage by the ball (about 0 off it, 1 on it), as read by the
        detector.
    mask : ndarray of bool, shape (h, w)
        The pixels to fit (the blob grown by a few pixels); taken as bool.
    centre : (float, float)
        The coverage's centroid ``(u, v)`` in the same pixels: the starting point, and the
        answer when the fit fails or wanders further than 1.5 px from it.

    Returns
    -------
    (u, v) : (float, float)
        The fitted centre, in the window's pixels (pixel (0, 0) is the centre of the
        top-left pixel).
    """
    mask = np.asarray(mask, dtype=bool)
    ys, xs = np.nonzero(mask)
    if xs.size < 2 * N_PARAMETERS:
        return centre
    xs, ys = xs.astype(np.float64), ys.astype(np.float64)
    a = coverage[mask].astype(np.float64)
    if float(np.clip(a, 0.0, None).sum()) <= 0.0:
        return centre
    p = _start(xs, ys, a, centre)
    k = min(math.ceil(float(p[3])) + 1, MAX_DISCS) if p[3] > 0.5 else 1
    offsets = (np.arange(k) + 0.5) / k - 0.5
    # with one disc the streak's length and direction are unseen: keep them still
    held = np.zeros(N_PARAMETERS)
    if k == 1:
        held[3] = held[4] = 1.0
    f, jac = _model(p, xs, ys, offsets)
    res = f - a
    cost = float(res @ res)
    damping = 1e-3
    for _ in range(_MAX_ITERATIONS):
        hess = jac.T @ jac
        scale = np.diag(hess) + held + 1e-9
        try:
            step = -np.linalg.solve(hess + np.diag(held) + damping * np.diag(scale),
                                    jac.T @ res)
        except np.linalg.LinAlgError:
            break
        q = p + step
        q[2] = max(q[2], 0.3)
        q[3] = abs(q[3])
        q[6] = min(max(q[6], 0.2), 3.0)
        f2, jac2 = _model(q, xs, ys, offsets)
        res2 = f2 - a
        cost2 = float(res2 @ res2)
        if cost2 < cost:
            p, jac, res, cost = q, jac2, res2, cost2
            damping = max(damping * 0.3, 1e-7)
            if abs(step[0]) < _STEP_DONE_PX and abs(step[1]) < _STEP_DONE_PX:
                break
        else:
            damping *= 10.0
            if damping > 1e3:
                break
    u, v = float(p[0]), float(p[1])
    if not (math.isfinite(u) and math.isfinite(v)) or \
            math.hypot(u - centre[0], v - centre[1]) > _MAX_MOVE_PX:
        return centre
    return u, v
