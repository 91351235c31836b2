"""The lens models a camera may have: OpenCV's pinhole distortions and Kannala-Brandt's fisheye.

Every model maps undistorted normalized coordinates ``x = (X / Z, Y / Z)`` to distorted ones
``xd``, which :class:`~courtside.core.geometry.camera.CameraModel` maps to pixels.

``pinhole-opencv5``, ``pinhole-opencv8``, ``pinhole-opencv12``
    OpenCV's ``projectPoints`` model (Brown 1966; the rational terms of Claus and
    Fitzgibbon 2005; Weng et al.'s 1992 thin prism), coefficients in OpenCV's order
    ``[k1, k2, p1, p2, k3, k4, k5, k6, s1, s2, s3, s4]``, truncated to the model's 5, 8 or 12::

        r2 = x^2 + y^2,  radial = (1 + k1 r2 + k2 r2^2 + k3 r2^3) / (1 + k4 r2 + k5 r2^2 + k6 r2^3)
        xd = x radial + 2 p1 x y + p2 (r2 + 2 x^2) + s1 r2 + s2 r2^2
        yd = y radial + p1 (r2 + 2 y^2) + 2 p2 x y + s3 r2 + s4 r2^2

``fisheye-kb4``
    Kannala and Brandt's generic model (2006) as ``cv2.fisheye`` writes it, ``[k1, k2, k3,
    k4]``::

        r = |x|,  theta = atan(r),  theta_d = theta (1 + k1 theta^2 + k2 theta^4
                                                     + k3 theta^6 + k4 theta^8)
        xd = x theta_d / r

Each model has :func:`distort`, :func:`distort_jacobians` (analytic derivatives with respect
to ``x`` and to the coefficients) and :func:`undistort` (Newton's method, vectorized).
"""

from __future__ import annotations

import numpy as np

from ..errors import FormatError

DEFAULT_MODEL = "pinhole-opencv5"
OPENCV_NAMES = ("k1", "k2", "p1", "p2", "k3", "k4", "k5", "k6", "s1", "s2", "s3", "s4")
#: Each model's coefficients, in OpenCV's order (``cv2.fisheye``'s for Kannala-Brandt).
MODEL_TERMS: dict[str, tuple[str, ...]] = {
    "pinhole-opencv5": OPENCV_NAMES[:5],
    "pinhole-opencv8": OPENCV_NAMES[:8],
    "pinhole-opencv12": OPENCV_NAMES,
    "fisheye-kb4": ("k1", "k2", "k3", "k4"),
}
LENS_MODELS = tuple(MODEL_TERMS)


def check_model(model: str) -> str:
    """Return ``model`` if it is a known lens model; raise FormatError otherwise."""
    if model not in MODEL_TERMS:
        raise FormatError(f"unknown lens model {model!r}; expected one of "
                          f"{', '.join(LENS_MODELS)}")
    return model


def is_fisheye(model: str) -> bool:
    return model.startswith("fisheye")


def _pinhole_coefficients(dist: np.ndarray) -> np.ndarray:
    return np.concatenate([np.asarray(dist, float).reshape(-1), np.zeros(12)])[:12]


def _pinhole_parts(xn: np.ndarray, d: np.ndarray):
    """``radial``, ``shift`` (tangential and prism) and intermediates of the pinhole model."""
    k1, k2, p1, p2, k3, k4, k5, k6, s1, s2, s3, s4 = d
    x, y = xn[:, 0], xn[:, 1]
    r2 = x * x + y * y
    num = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3))
    den = 1.0 + r2 * (k4 + r2 * (k5 + r2 * k6))
    radial = num / den
    sx = 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x) + r2 * (s1 + s2 * r2)
    sy = p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y + r2 * (s3 + s4 * r2)
    return radial, np.stack([sx, sy], axis=1), (x, y, r2, num, den)


def pinhole_with_jacobian(xn: np.ndarray, c) -> tuple[np.ndarray, np.ndarray, tuple]:
    """The pinhole model's distortion of ``xn`` (N, 2), its ``d xd / d xn`` (N, 2, 2) and
    intermediates ``(x, y, r2, num, den)``. ``c`` holds the 12 coefficients in OpenCV's
    order, each a number or, for points seen by different lenses, an array of shape (N,)."""
    k1, k2, p1, p2, k3, k4, k5, k6, s1, s2, s3, s4 = c
    radial, shift, (x, y, r2, num, den) = _pinhole_parts(xn, c)
    r4 = r2 * r2
    d_num = k1 + 2.0 * k2 * r2 + 3.0 * k3 * r4
    d_den = k4 + 2.0 * k5 * r2 + 3.0 * k6 * r4
    d_radial = (d_num * den - num * d_den) / (den * den)     # d radial / d r2
    d_sx = s1 + 2.0 * s2 * r2                                # d prism_x / d r2
    d_sy = s3 + 2.0 * s4 * r2
    xy = x * y
    d_xn = np.empty((len(x), 2, 2))
    d_xn[:, 0, 0] = radial + 2.0 * x * x * d_radial + 2.0 * p1 * y + 6.0 * p2 * x + 2.0 * x * d_sx
    d_xn[:, 0, 1] = 2.0 * xy * d_radial + 2.0 * p1 * x + 2.0 * p2 * y + 2.0 * y * d_sx
    d_xn[:, 1, 0] = 2.0 * xy * d_radial + 2.0 * p1 * x + 2.0 * p2 * y + 2.0 * x * d_sy
    d_xn[:, 1, 1] = radial + 2.0 * y * y * d_radial + 6.0 * p1 * y + 2.0 * p2 * x + 2.0 * y * d_sy
    return xn * radial[:, None] + shift, d_xn, (x, y, r2, num, den)


def distort(xn: np.ndarray, dist: np.ndarray, model: str) -> np.ndarray:
    """Distort normalized coordinates.

    Parameters
    ----------
    xn : ndarray, shape (N, 2)
        Undistorted normalized coordinates ``(X / Z, Y / Z)``.
    dist : ndarray, shape (M,)
        The model's coefficients (:data:`MODEL_TERMS`).
    model : str
        One of :data:`LENS_MODELS`.

    Returns
    -------
    ndarray, shape (N, 2)
    """
    xn = np.asarray(xn, dtype=float).reshape(-1, 2)
    if is_fisheye(model):
        scale, _ = _fisheye_scale(xn, np.asarray(dist, float))
        return xn * scale[:, None]
    radial, shift, _ = _pinhole_parts(xn, _pinhole_coefficients(dist))
    return xn * radial[:, None] + shift


def _fisheye_scale(xn: np.ndarray, d: np.ndarray):
    """``theta_d / r`` and ``theta`` of each point (1 and 0 at the centre)."""
    r = np.hypot(xn[:, 0], xn[:, 1])
    theta = np.arctan(r)
    t2 = theta * theta
    theta_d = theta * (1.0 + t2 * (d[0] + t2 * (d[1] + t2 * (d[2] + t2 * d[3]))))
    small = r < 1e-12
    scale = np.where(small, 1.0, theta_d / np.where(small, 1.0, r))
    return scale, theta


def distort_jacobians(
    xn: np.ndarray, dist: np.ndarray, model: str, *, coefficients: bool = True
) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """Distortion and its derivatives.

    Parameters
    ----------
    xn : ndarray, shape (N, 2)
    dist : ndarray, shape (M,)
    model : str
    coefficients : bool
        Whether to compute ``d_dist`` too (None otherwise: Newton's steps and the
        triangulation need ``d_xn`` only, and skipping it halves the cost on a few points).

    Returns
    -------
    xd : ndarray, shape (N, 2)
        Distorted normalized coordinates.
    d_xn : ndarray, shape (N, 2, 2)
        ``d xd / d xn``.
    d_dist : ndarray, shape (N, 2, M) or None
        ``d xd / d dist``, in the model's order.
    """
    xn = np.asarray(xn, dtype=float).reshape(-1, 2)
    d = np.asarray(dist, dtype=float).reshape(-1)
    if is_fisheye(model):
        return _fisheye_jacobians(xn, d, coefficients)
    n_terms = len(MODEL_TERMS[model])
    c = _pinhole_coefficients(d)
    xd, d_xn, (x, y, r2, num, den) = pinhole_with_jacobian(xn, c)
    if not coefficients:
        return xd, d_xn, None
    r4 = r2 * r2
    r6 = r4 * r2
    xy = x * y
    m = len(x)
    J = np.zeros((m, 2, 12))
    for i, rp in enumerate((r2, r4, r6)):
        J[:, 0, (0, 1, 4)[i]] = x * rp / den
        J[:, 1, (0, 1, 4)[i]] = y * rp / den
        J[:, 0, 5 + i] = -x * num * rp / (den * den)
        J[:, 1, 5 + i] = -y * num * rp / (den * den)
    J[:, 0, 2] = 2.0 * xy
    J[:, 1, 2] = r2 + 2.0 * y * y
    J[:, 0, 3] = r2 + 2.0 * x * x
    J[:, 1, 3] = 2.0 * xy
    J[:, 0, 8], J[:, 0, 9] = r2, r4
    J[:, 1, 10], J[:, 1, 11] = r2, r4
    return xd, d_xn, J[:, :, :n_terms]


def _fisheye_jacobians(xn: np.ndarray, d: np.ndarray, coefficients: bool = True):
    x, y = xn[:, 0], xn[:, 1]
    r = np.hypot(x, y)
    theta = np.arctan(r)
    t2 = theta * theta
    poly = 1.0 + t2 * (d[0] + t2 * (d[1] + t2 * (d[2] + t2 * d[3])))
    d_poly = 1.0 + t2 * (3.0 * d[0] + t2 * (5.0 * d[1] + t2 * (7.0 * d[2] + t2 * 9.0 * d[3])))
    theta_d = theta * poly
    small = r < 1e-6
    rs = np.where(small, 1.0, r)
    # scale = theta_d / r; (d scale / d r) / r, finite at the centre: 2 (k1 - 1/3) there.
    scale = np.where(small, 1.0 + (d[0] - 1.0 / 3.0) * r * r, theta_d / rs)
    d_theta_dr = 1.0 / (1.0 + r * r)
    ds_over_r = np.where(small, 2.0 * (d[0] - 1.0 / 3.0),
                         (d_poly * d_theta_dr * rs - theta_d) / (rs ** 3))
    m = len(x)
    d_xn = np.empty((m, 2, 2))
    d_xn[:, 0, 0] = scale + x * x * ds_over_r
    d_xn[:, 0, 1] = x * y * ds_over_r
    d_xn[:, 1, 0] = d_xn[:, 0, 1]
    d_xn[:, 1, 1] = scale + y * y * ds_over_r
    if not coefficients:
        return xn * scale[:, None], d_xn, None
    # d xd / d k_i = x theta^(2i + 1) / r.
    theta_over_r = np.where(small, 1.0, theta / rs)
    powers = np.stack([t2, t2 ** 2, t2 ** 3, t2 ** 4], axis=1) * theta_over_r[:, None]
    J = np.stack([x[:, None] * powers, y[:, None] * powers], axis=1)
    return xn * scale[:, None], d_xn, J


def undistort(xd: np.ndarray, dist: np.ndarray, model: str, *,
              iterations: int = 20) -> np.ndarray:
    """Invert :func:`distort`, vectorized over points.

    Parameters
    ----------
    xd : ndarray, shape (N, 2)
        Distorted normalized coordinates.
    dist : ndarray, shape (M,)
    model : str

    Returns
    -------
    ndarray, shape (N, 2)
        Undistorted normalized coordinates; converged to ~1e-14 wherever the distortion is
        invertible (inside the lens's usable field).
    """
    xd = np.asarray(xd, dtype=float).reshape(-1, 2)
    d = np.asarray(dist, dtype=float).reshape(-1)
    if is_fisheye(model):
        return _fisheye_undistort(xd, d, iterations)
    if not np.any(d):
        return xd.copy()
    c = _pinhole_coefficients(d)
    # OpenCV's undistortPoints iteration gives Newton a start inside its basin.
    xn = xd.copy()
    for _ in range(3):
        radial, shift, _ = _pinhole_parts(xn, c)
        xn = (xd - shift) / radial[:, None]
    for _ in range(iterations):
        f, J, _ = distort_jacobians(xn, d, model, coefficients=False)
        r = f - xd
        det = J[:, 0, 0] * J[:, 1, 1] - J[:, 0, 1] * J[:, 1, 0]
        det = np.where(np.abs(det) < 1e-12, 1e-12, det)
        step_x = (J[:, 1, 1] * r[:, 0] - J[:, 0, 1] * r[:, 1]) / det
        step_y = (-J[:, 1, 0] * r[:, 0] + J[:, 0, 0] * r[:, 1]) / det
        xn = xn - np.stack([step_x, step_y], axis=1)
        if np.max(np.abs(r), initial=0.0) < 1e-15:
            break
    return xn


def _fisheye_undistort(xd: np.ndarray, d: np.ndarray, iterations: int) -> np.ndarray:
    """Solve ``theta (1 + k1 theta^2 + ...) = |xd|`` for theta by Newton's method."""
    theta_d = np.hypot(xd[:, 0], xd[:, 1])
    theta = np.clip(theta_d, 0.0, np.pi / 2 - 1e-6)
    for _ in range(iterations):
        t2 = theta * theta
        f = theta * (1.0 + t2 * (d[0] + t2 * (d[1] + t2 * (d[2] + t2 * d[3])))) - theta_d
        df = 1.0 + t2 * (3.0 * d[0] + t2 * (5.0 * d[1] + t2 * (7.0 * d[2] + t2 * 9.0 * d[3])))
        theta = np.clip(theta - f / np.where(np.abs(df) < 1e-12, 1e-12, df), 0.0,
                        np.pi / 2 - 1e-9)
        if np.max(np.abs(f), initial=0.0) < 1e-15:
            break
    small = theta_d < 1e-12
    scale = np.where(small, 1.0, np.tan(theta) / np.where(small, 1.0, theta_d))
    return xd * scale[:, None]
