"""The truth simulator's own lens: OpenCV's 5-term Brown-Conrady model, forward and inverse.

This is deliberately separate code from :mod:`courtside.core.geometry.camera` (no "inverse
crime": what renders the court must not share code with what is fitted to it). A
:class:`CameraModel` is used only as a container of ``fx, fy, cx, cy, skew, dist,
image_size``; none of its methods is called here.

The model (Brown 1966, "Decentering distortion of lenses"; OpenCV's ``projectPoints``): a
camera-frame point ``X`` is divided by its depth, ``(x, y) = (X / Z, Y / Z)``, distorted by

    r2 = x^2 + y^2,    radial = 1 + k1 r2 + k2 r2^2 + k3 r2^3,
    xd = x radial + 2 p1 x y + p2 (r2 + 2 x^2),
    yd = y radial + p1 (r2 + 2 y^2) + 2 p2 x y,

and mapped to pixels by ``u = fx xd + skew yd + cx``, ``v = fy yd + cy``. Pixel (0, 0) is
the centre of the top-left pixel.

The inverse (pixels to viewing rays) solves ``distort(x, y) = (xd, yd)`` by a few
fixed-point steps (OpenCV's ``undistortPoints`` iteration) followed by Newton's method on
the 2x2 system, until the residual is below ``tol`` (1e-10 in normalized units by default,
about 1e-7 px), then takes one Newton step more (quadratic convergence: to ~1e-16). A point
counts as converged only where that residual is met *and* the Jacobian of the distortion
has a positive determinant, so that a root on the far side of the fold of the radial
polynomial (a ray outside the lens's field that the polynomial maps back into the image) is
refused. :mod:`.lens_grid` applies it to every sub-pixel of an image.
"""

from __future__ import annotations

import numpy as np

from ..geometry.camera import CameraModel

DEFAULT_TOL = 1e-10
_FIXED_POINT_STEPS = 3


def distort(x: np.ndarray, y: np.ndarray, dist) -> tuple[np.ndarray, np.ndarray]:
    """Apply the 5-term distortion to undistorted normalized coordinates.

    Parameters
    ----------
    x, y : ndarray, any shape (the same)
        Undistorted normalized coordinates ``X / Z``, ``Y / Z``.
    dist : array_like, shape (5,)
        ``[k1, k2, p1, p2, k3]``.

    Returns
    -------
    xd, yd : ndarray, the shape of ``x``
    """
    k1, k2, p1, p2, k3 = (float(d) for d in np.asarray(dist, dtype=float).reshape(-1)[:5])
    xx, yy, xy = x * x, y * y, x * y
    r2 = xx + yy
    radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3))
    xd = x * radial + (2.0 * p1) * xy + p2 * (r2 + 2.0 * xx)
    yd = y * radial + p1 * (r2 + 2.0 * yy) + (2.0 * p2) * xy
    return xd, yd


def _residual_and_jacobian(x, y, xd, yd, dist):
    """``distort(x, y) - (xd, yd)`` and the Jacobian ``d distort / d (x, y)``."""
    k1, k2, p1, p2, k3 = dist
    xx, yy, xy = x * x, y * y, x * y
    r2 = xx + yy
    radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3))
    ex = x * radial + (2.0 * p1) * xy + p2 * (r2 + 2.0 * xx) - xd
    ey = y * radial + p1 * (r2 + 2.0 * yy) + (2.0 * p2) * xy - yd
    d_radial2 = 2.0 * k1 + r2 * (4.0 * k2 + (6.0 * k3) * r2)      # 2 d(radial) / d(r2)
    j00 = radial + xx * d_radial2 + (2.0 * p1) * y + (6.0 * p2) * x
    j01 = xy * d_radial2 + (2.0 * p1) * x + (2.0 * p2) * y
    j11 = radial + yy * d_radial2 + (6.0 * p1) * y + (2.0 * p2) * x
    return ex, ey, j00, j01, j11


def _fixed_point_start(xd, yd, dist, steps):
    """OpenCV's undistortPoints iteration: ``x = (xd - tangential(x)) / radial(x)``."""
    k1, k2, p1, p2, k3 = dist
    x, y = xd.copy(), yd.copy()
    for _ in range(steps):
        xx, yy, xy = x * x, y * y, x * y
        r2 = xx + yy
        inv_radial = 1.0 / (1.0 + r2 * (k1 + r2 * (k2 + r2 * k3)))
        x = (xd - (2.0 * p1) * xy - p2 * (r2 + 2.0 * xx)) * inv_radial
        y = (yd - p1 * (r2 + 2.0 * yy) - (2.0 * p2) * xy) * inv_radial
    return x, y


def undistort(
    xd: np.ndarray, yd: np.ndarray, dist, *, x0: np.ndarray | None = None,
    y0: np.ndarray | None = None, tol: float = DEFAULT_TOL, max_iter: int = 30,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Invert :func:`distort` by Newton's method, vectorized.

    Parameters
    ----------
    xd, yd : ndarray, any shape (the same)
        Distorted normalized coordinates.
    dist : array_like, shape (5,)
        ``[k1, k2, p1, p2, k3]``.
    x0, y0 : ndarray, the shape of ``xd``, optional
        A starting point (for instance interpolated from a coarser grid). By default three
        fixed-point steps from ``(xd, yd)``.
    tol : float
        Convergence threshold on ``max(|distort(x, y) - (xd, yd)|)``, normalized units.
    max_iter : int
        Most Newton steps per point.

    Returns
    -------
    x, y : ndarray, float64, the shape of ``xd``
        Undistorted normalized coordinates; NaN where the iteration did not converge.
    converged : ndarray of bool, the shape of ``xd``
        Where the residual fell below ``tol`` at a root with a positive Jacobian determinant.
    """
    d = tuple(float(v) for v in np.asarray(dist, dtype=float).reshape(-1)[:5])
    shape = np.shape(xd)
    xd = np.asarray(xd, dtype=float).ravel()
    yd = np.asarray(yd, dtype=float).ravel()
    if x0 is None or y0 is None:
        x, y = _fixed_point_start(xd, yd, d, _FIXED_POINT_STEPS)
    else:
        x = np.array(x0, dtype=float).ravel()
        y = np.array(y0, dtype=float).ravel()
    converged = np.zeros(xd.shape, bool)
    # The working set: every point at first (views of the outputs, updated in place), then
    # only those still iterating (compressed copies, written back as they converge). A
    # point that meets the tolerance takes its Newton step once more, as a polish.
    idx = None
    xa, ya, xda, yda = x, y, xd, yd
    with np.errstate(all="ignore"):
        for _ in range(max_iter + 1):
            ex, ey, j00, j01, j11 = _residual_and_jacobian(xa, ya, xda, yda, d)
            det = j00 * j11 - j01 * j01
            step_x = (j11 * ex - j01 * ey) / det      # J^-1 (ex, ey), J symmetric
            step_y = (j00 * ey - j01 * ex) / det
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
    x[~converged] = np.nan
    y[~converged] = np.nan
    return x.reshape(shape), y.reshape(shape), converged.reshape(shape)


def max_residual(x: np.ndarray, y: np.ndarray, xd: np.ndarray, yd: np.ndarray, dist) -> float:
    """``max |distort(x, y) - (xd, yd)|`` over finite points, normalized units (0 if none)."""
    px, py = distort(np.asarray(x, float), np.asarray(y, float), dist)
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
        Read for its intrinsics only.
    uv : ndarray, shape (N, 2)
        Distorted pixels.

    Returns
    -------
    xy : ndarray, shape (N, 2)
        The ray through each pixel is ``(x, y, 1)`` in the camera frame; NaN where the
        inverse did not converge.
    converged : ndarray of bool, shape (N,)
    """
    uv = np.asarray(uv, dtype=float).reshape(-1, 2)
    xd, yd = pixels_to_normalized(camera, uv[:, 0], uv[:, 1])
    x, y, ok = undistort(xd, yd, camera.dist)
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
        pixel's ray, by :func:`undistort`, leads back to the point (to 1e-9).
    """
    X = np.asarray(X_cam, dtype=float).reshape(-1, 3)
    front = X[:, 2] > 1e-3
    with np.errstate(all="ignore"):
        x = np.where(front, X[:, 0] / X[:, 2], np.nan)
        y = np.where(front, X[:, 1] / X[:, 2], np.nan)
        xd, yd = distort(x, y, camera.dist)
        u, v = normalized_to_pixels(camera, xd, yd)
        xb, yb, ok = undistort(xd, yd, camera.dist)
        valid = front & ok & (np.maximum(np.abs(xb - x), np.abs(yb - y)) < 1e-9)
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
