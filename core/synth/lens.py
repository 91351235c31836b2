"""The truth simulator's own lens: OpenCV's pinhole distortions and Kannala-Brandt's fisheye,
forward and inverse.

This is deliberately separate code from :mod:`courtside.core.geometry.camera` and
:mod:`courtside.core.geometry.distortion` (no "inverse crime": what renders the court must
not share code with what is fitted to it). A :class:`CameraModel` is used only as a
container of ``fx, fy, cx, cy, skew, dist, image_size, model``; none of its methods is
called here.

The models (a camera-frame point ``X`` seen along the ray ``(x, y) = (X / Z, Y / Z)``):

``pinhole-opencv5``, ``pinhole-opencv8``, ``pinhole-opencv12``
    OpenCV's ``projectPoints`` (Brown 1966, "Decentering distortion of lenses"; the rational
    terms of Claus and Fitzgibbon 2005; Weng et al.'s 1992 thin prism), coefficients
    ``[k1, k2, p1, p2, k3, k4, k5, k6, s1, s2, s3, s4]`` truncated to 5, 8 or 12::

        r2 = x^2 + y^2,
        radial = (1 + k1 r2 + k2 r2^2 + k3 r2^3) / (1 + k4 r2 + k5 r2^2 + k6 r2^3),
        xd = x radial + 2 p1 x y + p2 (r2 + 2 x^2) + s1 r2 + s2 r2^2,
        yd = y radial + p1 (r2 + 2 y^2) + 2 p2 x y + s3 r2 + s4 r2^2.

``fisheye-kb4``
    Kannala and Brandt's model (2006) as ``cv2.fisheye`` writes it, ``[k1, k2, k3, k4]``::

        theta = atan2(hypot(X, Y), Z),
        theta_d = theta (1 + k1 theta^2 + k2 theta^4 + k3 theta^6 + k4 theta^8),
        (xd, yd) = (X, Y) theta_d / hypot(X, Y).

Distorted normalized coordinates map to pixels by ``u = fx xd + skew yd + cx``,
``v = fy yd + cy``. Pixel (0, 0) is the centre of the top-left pixel.

The inverse (pixels to viewing rays) of a pinhole model solves ``distort(x, y) = (xd, yd)``
by a few fixed-point steps (OpenCV's ``undistortPoints`` iteration) followed by Newton's
method on the 2x2 system, until the residual is below ``tol`` (1e-10 in normalized units by
default, about 1e-7 px), then takes one Newton step more (quadratic convergence: to
~1e-16). A point counts as converged only where that residual is met *and* the Jacobian of
the distortion has a positive determinant (and the rational denominator is positive), so
that a root on the far side of the fold of the radial polynomial (a ray outside the lens's
field that the polynomial maps back into the image) is refused. The fisheye's inverse solves
``theta_d(theta) = |(xd, yd)|`` by a 1-D Newton iteration kept inside a bracket, on the
first branch of ``theta_d`` only: where ``theta_d`` stops increasing, or at 90 degrees off
the axis (beyond which a ray is not ``(x, y, 1)``), the lens's field ends and a point beyond
is refused. :mod:`.lens_grid` applies the inverse to every sub-pixel of an image.
"""

from __future__ import annotations

import functools

import numpy as np

from ..errors import CourtsideError
from ..geometry.camera import CameraModel

DEFAULT_MODEL = "pinhole-opencv5"
#: How many coefficients each lens model takes (OpenCV's order; ``cv2.fisheye``'s).
MODEL_TERM_COUNTS = {"pinhole-opencv5": 5, "pinhole-opencv8": 8, "pinhole-opencv12": 12,
                     "fisheye-kb4": 4}
DEFAULT_TOL = 1e-10
_FIXED_POINT_STEPS = 3
_HALF_PI = 0.5 * np.pi


def lens_family(dist, model: str = DEFAULT_MODEL) -> tuple[str, tuple[float, ...]]:
    """Which code evaluates a lens, and its coefficients.

    Parameters
    ----------
    dist : array_like, shape (M,)
        The model's coefficients; a pinhole model's may be shorter (padded with zeros).
    model : str
        One of :data:`MODEL_TERM_COUNTS`.

    Returns
    -------
    family : {"brown5", "rational", "fisheye"}
        ``"brown5"`` for a pinhole lens whose terms beyond ``k3`` are all zero (the fast
        5-term code, whatever the model's name), ``"rational"`` for other pinhole lenses.
    coefficients : tuple of float
        ``[k1, k2, p1, p2, k3]``, the 12 pinhole terms, or the fisheye's ``[k1, k2, k3, k4]``.
    """
    if model not in MODEL_TERM_COUNTS:
        raise CourtsideError(f"unknown lens model {model!r}; expected one of "
                             f"{', '.join(MODEL_TERM_COUNTS)}")
    d = np.asarray(dist, dtype=float).reshape(-1)
    n = MODEL_TERM_COUNTS[model]
    if d.size > n or (model.startswith("fisheye") and d.size != n):
        raise CourtsideError(f"the {model} lens model has {n} coefficients, got {d.size}")
    if model.startswith("fisheye"):
        return "fisheye", tuple(float(v) for v in d)
    c = tuple(float(v) for v in np.concatenate([d, np.zeros(12 - d.size)]))
    if not any(c[5:]):
        return "brown5", c[:5]
    return "rational", c


# --- the forward maps -----------------------------------------------------------------------
def distort(
    x: np.ndarray, y: np.ndarray, dist, model: str = DEFAULT_MODEL
) -> tuple[np.ndarray, np.ndarray]:
    """Apply the lens's distortion to undistorted normalized coordinates.

    Parameters
    ----------
    x, y : ndarray, any shape (the same)
        Undistorted normalized coordinates ``X / Z``, ``Y / Z`` (``Z > 0``).
    dist : array_like, shape (M,)
        The model's coefficients (:func:`lens_family`).
    model : str
        One of :data:`MODEL_TERM_COUNTS`.

    Returns
    -------
    xd, yd : ndarray, the shape of ``x``
    """
    family, c = lens_family(dist, model)
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    if family == "brown5":
        return _brown5(x, y, c)
    if family == "rational":
        return _rational(x, y, c)
    return distort_rays(x, y, np.ones_like(x), dist, model)


def distort_rays(
    X: np.ndarray, Y: np.ndarray, Z: np.ndarray, dist, model: str = DEFAULT_MODEL
) -> tuple[np.ndarray, np.ndarray]:
    """Distorted normalized coordinates of camera-frame rays.

    A pinhole model sees the ray through ``(X / Z, Y / Z)``; the fisheye takes the ray's
    angle from the axis, ``theta = atan2(hypot(X, Y), Z)``, without dividing by ``Z``.

    Parameters
    ----------
    X, Y, Z : ndarray, any shape (the same)
        Ray directions (or points) in the camera frame, of any length; ``Z > 0`` for a
        pinhole model.
    dist : array_like, shape (M,)
    model : str

    Returns
    -------
    xd, yd : ndarray, the shape of ``X``
    """
    family, c = lens_family(dist, model)
    X, Y, Z = (np.asarray(a, dtype=float) for a in (X, Y, Z))
    if family != "fisheye":
        return distort(X / Z, Y / Z, dist, model)
    rho = np.hypot(X, Y)
    theta = np.arctan2(rho, Z)
    theta_d = _fisheye_theta_d(theta, c)
    with np.errstate(divide="ignore", invalid="ignore"):
        scale = np.where(rho > 0.0, theta_d / np.where(rho > 0.0, rho, 1.0), 1.0 / Z)
    return X * scale, Y * scale


def _brown5(x, y, c):
    """The 5-term model, ``c = (k1, k2, p1, p2, k3)``."""
    k1, k2, p1, p2, k3 = c
    xx, yy, xy = x * x, y * y, x * y
    r2 = xx + yy
    radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3))
    xd = x * radial + (2.0 * p1) * xy + p2 * (r2 + 2.0 * xx)
    yd = y * radial + p1 * (r2 + 2.0 * yy) + (2.0 * p2) * xy
    return xd, yd


def _rational_parts(x, y, c):
    """``radial``, the tangential-and-prism shift and ``xx, yy, xy, r2, 1 / den``."""
    k1, k2, p1, p2, k3, k4, k5, k6, s1, s2, s3, s4 = c
    xx, yy, xy = x * x, y * y, x * y
    r2 = xx + yy
    inv_den = 1.0 / (1.0 + r2 * (k4 + r2 * (k5 + r2 * k6)))
    radial = (1.0 + r2 * (k1 + r2 * (k2 + r2 * k3))) * inv_den
    sx = (2.0 * p1) * xy + p2 * (r2 + 2.0 * xx) + r2 * (s1 + s2 * r2)
    sy = p1 * (r2 + 2.0 * yy) + (2.0 * p2) * xy + r2 * (s3 + s4 * r2)
    return radial, sx, sy, (xx, yy, xy, r2, inv_den)


def _rational(x, y, c):
    """The 12-term rational and thin-prism model."""
    radial, sx, sy, _ = _rational_parts(x, y, c)
    return x * radial + sx, y * radial + sy


def _fisheye_theta_d(theta, c):
    """``theta (1 + k1 theta^2 + k2 theta^4 + k3 theta^6 + k4 theta^8)``."""
    k1, k2, k3, k4 = c
    t2 = theta * theta
    return theta * (1.0 + t2 * (k1 + t2 * (k2 + t2 * (k3 + t2 * k4))))


def _fisheye_slope(theta, c):
    """``d theta_d / d theta``."""
    k1, k2, k3, k4 = c
    t2 = theta * theta
    return 1.0 + t2 * (3.0 * k1 + t2 * (5.0 * k2 + t2 * (7.0 * k3 + t2 * (9.0 * k4))))


@functools.lru_cache(maxsize=32)
def fisheye_field_limit(c: tuple[float, float, float, float]) -> float:
    """The fisheye's field: the angle off the axis, radians, up to which ``theta_d`` grows.

    The first zero of ``d theta_d / d theta`` in ``(0, pi / 2)``, or ``pi / 2`` (where a ray
    stops being ``(x, y, 1)``) if it has none.

    Parameters
    ----------
    c : tuple of float, shape (4,)
        ``(k1, k2, k3, k4)``.
    """
    k1, k2, k3, k4 = c
    # d theta_d / d theta = 1 + 3 k1 t + 5 k2 t^2 + 7 k3 t^3 + 9 k4 t^4, t = theta^2, is 1 at
    # t = 0: the field ends at its first positive real root (np.roots drops leading zeros).
    roots = np.roots([9.0 * k4, 7.0 * k3, 5.0 * k2, 3.0 * k1, 1.0])
    real = roots.real[(np.abs(roots.imag) <= 1e-9 * np.abs(roots)) & (roots.real > 0.0)]
    return float(min(_HALF_PI, *np.sqrt(real))) if real.size else _HALF_PI


# --- the inverse ----------------------------------------------------------------------------
def _brown5_residual_and_jacobian(x, y, xd, yd, c):
    """``distort(x, y) - (xd, yd)`` and ``d distort / d (x, y)`` (symmetric) of the 5 terms."""
    k1, k2, p1, p2, k3 = c
    xx, yy, xy = x * x, y * y, x * y
    r2 = xx + yy
    radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3))
    ex = x * radial + (2.0 * p1) * xy + p2 * (r2 + 2.0 * xx) - xd
    ey = y * radial + p1 * (r2 + 2.0 * yy) + (2.0 * p2) * xy - yd
    d_radial2 = 2.0 * k1 + r2 * (4.0 * k2 + (6.0 * k3) * r2)      # 2 d(radial) / d(r2)
    j00 = radial + xx * d_radial2 + (2.0 * p1) * y + (6.0 * p2) * x
    j01 = xy * d_radial2 + (2.0 * p1) * x + (2.0 * p2) * y
    j11 = radial + yy * d_radial2 + (6.0 * p1) * y + (2.0 * p2) * x
    return ex, ey, j00, j01, j01, j11


def _rational_residual_and_jacobian(x, y, xd, yd, c):
    """``distort(x, y) - (xd, yd)`` and ``d distort / d (x, y)`` of the 12 terms; the thin
    prism makes the Jacobian unsymmetric (``j01 != j10``)."""
    k1, k2, p1, p2, k3, k4, k5, k6, s1, s2, s3, s4 = c
    radial, sx, sy, (xx, yy, xy, r2, inv_den) = _rational_parts(x, y, c)
    ex = x * radial + sx - xd
    ey = y * radial + sy - yd
    d_num = k1 + r2 * (2.0 * k2 + (3.0 * k3) * r2)
    d_den = k4 + r2 * (2.0 * k5 + (3.0 * k6) * r2)
    d_radial2 = 2.0 * (d_num - radial * d_den) * inv_den          # 2 d(radial) / d(r2)
    d_sx2 = 2.0 * s1 + (4.0 * s2) * r2                             # 2 d(prism x) / d(r2)
    d_sy2 = 2.0 * s3 + (4.0 * s4) * r2
    j_shared = xy * d_radial2 + (2.0 * p1) * x + (2.0 * p2) * y
    j00 = radial + xx * d_radial2 + (2.0 * p1) * y + (6.0 * p2) * x + x * d_sx2
    j01 = j_shared + y * d_sx2
    j10 = j_shared + x * d_sy2
    j11 = radial + yy * d_radial2 + (6.0 * p1) * y + (2.0 * p2) * x + y * d_sy2
    return ex, ey, j00, j01, j10, j11


def _fixed_point_start(xd, yd, family, c, steps):
    """OpenCV's undistortPoints iteration: ``x = (xd - shift(x)) / radial(x)``."""
    x, y = xd.copy(), yd.copy()
    for _ in range(steps):
        if family == "brown5":
            k1, k2, p1, p2, k3 = c
            xx, yy, xy = x * x, y * y, x * y
            r2 = xx + yy
            inv_radial = 1.0 / (1.0 + r2 * (k1 + r2 * (k2 + r2 * k3)))
            x = (xd - (2.0 * p1) * xy - p2 * (r2 + 2.0 * xx)) * inv_radial
            y = (yd - p1 * (r2 + 2.0 * yy) - (2.0 * p2) * xy) * inv_radial
        else:
            radial, sx, sy, _ = _rational_parts(x, y, c)
            x, y = (xd - sx) / radial, (yd - sy) / radial
    return x, y


def undistort(
    xd: np.ndarray, yd: np.ndarray, dist, model: str = DEFAULT_MODEL, *,
    x0: np.ndarray | None = None, y0: np.ndarray | None = None, tol: float = DEFAULT_TOL,
    max_iter: int = 30,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Invert :func:`distort` by Newton's method, vectorized.

    Parameters
    ----------
    xd, yd : ndarray, any shape (the same)
        Distorted normalized coordinates.
    dist : array_like, shape (M,)
        The model's coefficients (:func:`lens_family`).
    model : str
        One of :data:`MODEL_TERM_COUNTS`.
    x0, y0 : ndarray, the shape of ``xd``, optional
        A starting point (for instance interpolated from a coarser grid). By default three
        fixed-point steps from ``(xd, yd)`` (a pinhole lens) or ``theta = |(xd, yd)|`` (the
        fisheye).
    tol : float
        Convergence threshold on ``max(|distort(x, y) - (xd, yd)|)`` (the fisheye's: on
        ``|theta_d(theta) - |(xd, yd)||``), normalized units.
    max_iter : int
        Most Newton steps per point.

    Returns
    -------
    x, y : ndarray, float64, the shape of ``xd``
        Undistorted normalized coordinates; NaN where the iteration did not converge.
    converged : ndarray of bool, the shape of ``xd``
        Where the residual fell below ``tol`` inside the lens's field: at a root with a
        positive Jacobian determinant and rational denominator (a pinhole lens), or on the
        increasing branch of ``theta_d`` below 90 degrees (the fisheye).
    """
    family, c = lens_family(dist, model)
    shape = np.shape(xd)
    xd = np.asarray(xd, dtype=float).ravel()
    yd = np.asarray(yd, dtype=float).ravel()
    start = None if x0 is None or y0 is None else (np.array(x0, dtype=float).ravel(),
                                                    np.array(y0, dtype=float).ravel())
    if family == "fisheye":
        x, y, converged = _undistort_fisheye(xd, yd, c, start, tol, max_iter)
    else:
        x, y, converged = _undistort_pinhole(xd, yd, family, c, start, tol, max_iter)
    return x.reshape(shape), y.reshape(shape), converged.reshape(shape)


def _undistort_pinhole(xd, yd, family, c, start, tol, max_iter):
    """Newton's method on the 2x2 system of a pinhole lens; flat arrays."""
    if start is None:
        x, y = _fixed_point_start(xd, yd, family, c, _FIXED_POINT_STEPS)
    else:
        x, y = start
    residual_and_jacobian = (_brown5_residual_and_jacobian if family == "brown5"
                             else _rational_residual_and_jacobian)
    converged = np.zeros(xd.shape, bool)
    # The working set: every point at first (views of the outputs, updated in place), then
    # only those still iterating (compressed copies, written back as they converge). A
    # point that meets the tolerance takes its Newton step once more, as a polish.
    idx = None
    xa, ya, xda, yda = x, y, xd, yd
    with np.errstate(all="ignore"):
        for _ in range(max_iter + 1):
            ex, ey, j00, j01, j10, j11 = residual_and_jacobian(xa, ya, xda, yda, c)
            det = j00 * j11 - j01 * j10
            step_x = (j11 * ex - j01 * ey) / det      # J^-1 (ex, ey)
            step_y = (j00 * ey - j10 * ex) / det
            done = np.maximum(np.abs(ex), np.abs(ey)) < tol
            good = done & (det > 0.0)
            keep = ~done & np.isfinite(ex) & np.isfinite(ey) & (det != 0.0)
            if idx is None:
                converged |= good
                x[done] -= step_x[done]
                y[done] -= step_y[done]
            else:
                converged[idx[good]] = True
                x[idx[done]] = xa[done] - step_x[done]
                y[idx[done]] = ya[done] - step_y[done]
            if not keep.any():
                break
            if idx is None and keep.all():
                xa -= step_x
                ya -= step_y
                continue
            idx = np.flatnonzero(keep) if idx is None else idx[keep]
            xa, ya = (xa - step_x)[keep], (ya - step_y)[keep]
            xda, yda = xda[keep], yda[keep]
        if family == "rational":     # a root beyond a pole of the radial factor is refused
            k4, k5, k6 = c[5:8]
            r2 = x * x + y * y
            converged &= 1.0 + r2 * (k4 + r2 * (k5 + r2 * k6)) > 0.0
    x[~converged] = np.nan
    y[~converged] = np.nan
    return x, y, converged


def _undistort_fisheye(xd, yd, c, start, tol, max_iter):
    """Solve ``theta_d(theta) = |(xd, yd)|`` on ``[0, limit)`` by Newton's method, bisecting
    where a step would leave the bracket of the root; flat arrays."""
    limit = fisheye_field_limit(c)
    target = np.hypot(xd, yd)
    with np.errstate(all="ignore"):
        if start is None:
            theta = target.copy()
        else:
            theta = np.arctan(np.hypot(*start))
        theta = np.where((theta >= 0.0) & (theta < limit), theta, 0.5 * limit)
        # theta_d increases on [0, limit]: a root exists below it only for a smaller target.
        idx = np.flatnonzero(target < _fisheye_theta_d(limit, c))
        solved = np.full(target.shape, np.nan)
        th, tg = theta[idx], target[idx]
        lo, hi = np.zeros_like(th), np.full_like(th, limit)
        for _ in range(max_iter + 1):
            f = _fisheye_theta_d(th, c) - tg
            newton = th - f / _fisheye_slope(th, c)
            done = np.abs(f) < tol
            solved[idx[done]] = newton[done]
            keep = ~done & np.isfinite(f)
            if not keep.any():
                break
            hi = np.where(f > 0.0, th, hi)
            lo = np.where(f < 0.0, th, lo)
            newton = np.where((newton > lo) & (newton < hi), newton, 0.5 * (lo + hi))
            idx, th, tg, lo, hi = idx[keep], newton[keep], tg[keep], lo[keep], hi[keep]
        converged = (solved >= 0.0) & (solved < limit)
        scale = np.where(target > 0.0, np.tan(solved) / np.where(target > 0.0, target, 1.0),
                         1.0)
    scale[~converged] = np.nan
    return xd * scale, yd * scale, converged


def max_residual(
    x: np.ndarray, y: np.ndarray, xd: np.ndarray, yd: np.ndarray, dist,
    model: str = DEFAULT_MODEL,
) -> float:
    """``max |distort(x, y) - (xd, yd)|`` over finite points, normalized units (0 if none)."""
    px, py = distort(np.asarray(x, float), np.asarray(y, float), dist, model)
    err = np.maximum(np.abs(px - xd), np.abs(py - yd))
    err = err[np.isfinite(err)]
    return float(err.max()) if err.size else 0.0


# --- pixels ---------------------------------------------------------------------------------
def normalized_to_pixels(camera: CameraModel, xd: np.ndarray, yd: np.ndarray):
    """Distorted normalized coordinates to pixels: ``u = fx xd + skew yd + cx``,
    ``v = fy yd + cy``. Any shape; returns ``(u, v)``."""
    return camera.fx * xd + camera.skew * yd + camera.cx, camera.fy * yd + camera.cy


def pixels_to_normalized(camera: CameraModel, u: np.ndarray, v: np.ndarray):
    """Pixels to distorted normalized coordinates, the inverse of
    :func:`normalized_to_pixels`. Any shape; returns ``(xd, yd)``."""
    yd = (np.asarray(v, float) - camera.cy) / camera.fy
    xd = (np.asarray(u, float) - camera.cx - camera.skew * yd) / camera.fx
    return xd, yd


def pixel_rays(camera: CameraModel, uv: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Viewing rays of pixels: undistorted normalized coordinates ``(X/Z, Y/Z)``.

    Parameters
    ----------
    camera : CameraModel
        Read for its intrinsics and lens model only.
    uv : ndarray, shape (N, 2)
        Distorted pixels.

    Returns
    -------
    xy : ndarray, shape (N, 2)
        The ray through each pixel is ``(x, y, 1)`` in the camera frame; NaN where the
        inverse did not converge (or, for a fisheye, the ray is 90 degrees or more off the
        axis).
    converged : ndarray of bool, shape (N,)
    """
    uv = np.asarray(uv, dtype=float).reshape(-1, 2)
    xd, yd = pixels_to_normalized(camera, uv[:, 0], uv[:, 1])
    x, y, ok = undistort(xd, yd, camera.dist, camera.model)
    return np.column_stack([x, y]), ok


def project_camera_points(
    camera: CameraModel, X_cam: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Project camera-frame points to distorted pixels.

    Parameters
    ----------
    camera : CameraModel
    X_cam : ndarray, shape (N, 3)

    Returns
    -------
    uv : ndarray, shape (N, 2)
        NaN for points not in front of the camera.
    valid : ndarray of bool, shape (N,)
        In front of the camera (``Z > 1 mm``) and inside the lens's invertible field: the
        pixel's ray, by :func:`undistort`, leads back to the point (to 1e-9, relative to the
        ray's ``|(x, y)|`` where that is more than 1).
    """
    X = np.asarray(X_cam, dtype=float).reshape(-1, 3)
    front = X[:, 2] > 1e-3
    with np.errstate(all="ignore"):
        Z = np.where(front, X[:, 2], np.nan)
        x, y = X[:, 0] / Z, X[:, 1] / Z
        xd, yd = distort_rays(X[:, 0], X[:, 1], Z, camera.dist, camera.model)
        u, v = normalized_to_pixels(camera, xd, yd)
        xb, yb, ok = undistort(xd, yd, camera.dist, camera.model)
        err = np.maximum(np.abs(xb - x), np.abs(yb - y))
        valid = front & ok & (err < 1e-9 * np.maximum(1.0, np.hypot(x, y)))
    return np.column_stack([u, v]), valid


def project_points(
    camera: CameraModel, R_cam_world: np.ndarray, t_cam_world: np.ndarray, X_world: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Project world points, ``x_cam = R_cam_world @ x_world + t_cam_world``.

    Parameters
    ----------
    camera : CameraModel
    R_cam_world : ndarray, shape (3, 3)
    t_cam_world : ndarray, shape (3,)
    X_world : ndarray, shape (N, 3)

    Returns
    -------
    uv : ndarray, shape (N, 2)
    valid : ndarray of bool, shape (N,)
        As for :func:`project_camera_points`.
    """
    R = np.asarray(R_cam_world, float).reshape(3, 3)
    t = np.asarray(t_cam_world, float).reshape(3)
    X = np.asarray(X_world, dtype=float).reshape(-1, 3) @ R.T + t
    return project_camera_points(camera, X)
