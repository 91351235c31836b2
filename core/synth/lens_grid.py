"""The viewing ray of every sub-pixel of an image, through the synth's own lens.

The renderer needs millions of rays per image, each exact to 1e-10 in normalized units: the
inverse of the distortion (:func:`.lens.undistort`) is taken on a grid of nodes and
interpolated to every sub-pixel. For the 5-term model the interpolation is polished by a
Newton step done in place on preallocated buffers (the allocations of ordinary numpy
expressions would cost more than the arithmetic), then checked; the other models' samples
are polished by :func:`.lens.undistort` itself, started from the interpolation.
"""

from __future__ import annotations

import numpy as np

from ..geometry.camera import CameraModel
from .lens import DEFAULT_TOL, lens_family, pixels_to_normalized, undistort

_NODE_SPACING_PX = 4.0


def subpixel_offsets(supersample: int) -> tuple[np.ndarray, np.ndarray]:
    """Sample offsets from the pixel centre of an "n-rooks" sub-pixel pattern.

    Sample ``(j, i)`` (sub-row ``j``, sub-column ``i``) sits ``(i + (j + 0.5) / s) / s - 0.5``
    across and ``(j + (i + 0.5) / s) / s - 0.5`` down: the regular grid sheared by less than
    a sub-pixel, so that the ``s * s`` samples have ``s * s`` distinct columns and rows. An
    edge near a pixel axis then moves the pixel's value in ``s * s`` steps rather than ``s``;
    the pattern is centred on the pixel centre and symmetric under a half turn.

    Returns
    -------
    across, down : ndarray, shape (s, s)
        Indexed ``[j, i]``, pixels.
    """
    s = int(supersample)
    k = np.arange(s, dtype=float)
    j, i = np.meshgrid(k, k, indexing="ij")
    return (i + (j + 0.5) / s) / s - 0.5, (j + (i + 0.5) / s) / s - 0.5


def _newton_step_inplace(x, y, xd, yd, dist, w) -> None:
    """One Newton step on ``distort(x, y) = (xd, yd)`` in place, on work buffers ``w``."""
    k1, k2, p1, p2, k3 = dist
    xx, yy, xy, r2, rad, ex, ey, dr, j00, j01, j11, t = w
    np.multiply(x, x, out=xx)
    np.multiply(y, y, out=yy)
    np.multiply(x, y, out=xy)
    np.add(xx, yy, out=r2)
    np.multiply(r2, k3, out=rad)
    rad += k2
    rad *= r2
    rad += k1
    rad *= r2
    rad += 1.0
    _residual_inplace(x, y, xd, yd, (p1, p2), w)
    np.multiply(r2, 6.0 * k3, out=dr)
    dr += 4.0 * k2
    dr *= r2
    dr += 2.0 * k1
    np.multiply(xx, dr, out=j00)
    j00 += rad
    j00 += np.multiply(y, 2.0 * p1, out=t)
    j00 += np.multiply(x, 6.0 * p2, out=t)
    np.multiply(yy, dr, out=j11)
    j11 += rad
    j11 += np.multiply(y, 6.0 * p1, out=t)
    j11 += np.multiply(x, 2.0 * p2, out=t)
    np.multiply(xy, dr, out=j01)
    j01 += np.multiply(x, 2.0 * p1, out=t)
    j01 += np.multiply(y, 2.0 * p2, out=t)
    # (x, y) -= J^-1 (ex, ey): det in dr, the steps through t.
    np.multiply(j00, j11, out=dr)
    dr -= np.multiply(j01, j01, out=t)
    np.multiply(j11, ex, out=t)
    t -= np.multiply(j01, ey, out=xx)
    t /= dr
    x -= t
    np.multiply(j00, ey, out=t)
    t -= np.multiply(j01, ex, out=xx)
    t /= dr
    y -= t


def _residual_inplace(x, y, xd, yd, p, w) -> None:
    """``(ex, ey) = distort(x, y) - (xd, yd)`` given ``xx, yy, xy, r2, rad`` in ``w``."""
    p1, p2 = p
    xx, yy, xy, r2, rad, ex, ey, _, _, _, _, t = w
    np.multiply(x, rad, out=ex)
    ex += np.multiply(xy, 2.0 * p1, out=t)
    np.multiply(xx, 2.0, out=t)
    t += r2
    t *= p2
    ex += t
    ex -= xd
    np.multiply(y, rad, out=ey)
    ey += np.multiply(xy, 2.0 * p2, out=t)
    np.multiply(yy, 2.0, out=t)
    t += r2
    t *= p1
    ey += t
    ey -= yd


def _residual_norm_inplace(x, y, xd, yd, dist, w) -> np.ndarray:
    """``max(|ex|, |ey|)`` of the distortion residual, in a work buffer."""
    k1, k2, p1, p2, k3 = dist
    xx, yy, xy, r2, rad, ex, ey = w[:7]
    np.multiply(x, x, out=xx)
    np.multiply(y, y, out=yy)
    np.multiply(x, y, out=xy)
    np.add(xx, yy, out=r2)
    np.multiply(r2, k3, out=rad)
    rad += k2
    rad *= r2
    rad += k1
    rad *= r2
    rad += 1.0
    _residual_inplace(x, y, xd, yd, (p1, p2), w)
    np.abs(ex, out=ex)
    np.abs(ey, out=ey)
    return np.maximum(ex, ey, out=ex)


def subpixel_ray_bands(
    camera: CameraModel, supersample: int, rows_per_band: int = 1, *, tol: float = DEFAULT_TOL,
):
    """The viewing ray of every sub-pixel of an image, a band of pixel rows at a time.

    The exact inverse (:func:`undistort`) is taken on nodes every 4 pixels; each sub-pixel
    starts from the bilinear interpolation of the nodes (within ~1e-6). A 5-term lens's
    samples are polished by a Newton step on the distortion (quadratic convergence: to
    ~1e-12), then checked: any sample whose residual is still above ``tol`` is solved again
    on its own by :func:`undistort`. Other lenses' samples are solved by :func:`undistort`
    from the interpolation (and once more from its default start where that fails).

    Parameters
    ----------
    camera : CameraModel
        Read for its intrinsics, lens model and image size only.
    supersample : int
        Sub-pixels per pixel side, in the pattern of :func:`subpixel_offsets`.
    rows_per_band : int
        Pixel rows per band.
    tol : float
        Convergence threshold, normalized units.

    Yields
    ------
    r0, r1 : int
        The band's pixel rows ``[r0, r1)``.
    x, y : ndarray, shape (s * s, r1 - r0, W), float64
        Undistorted normalized coordinates, phase-major: sample ``(j, i)`` of pixel
        ``(row, col)`` is at ``[j * s + i, row - r0, col]`` (so a pixel's area average is the
        mean over axis 0); the ray is ``(x, y, 1)``. NaN where the inverse did not converge
        (outside the lens's field). Fresh for each band.
    n_failed : int
        How many samples of the band did not converge.
    """
    s = int(supersample)
    width, height = camera.image_size
    family, dist = lens_family(camera.dist, camera.model)
    across, down = (a.ravel() for a in subpixel_offsets(s))
    h = _NODE_SPACING_PX
    nu = int(np.ceil((width + 1.0) / h)) + 2
    nv = int(np.ceil((height + 1.0) / h)) + 2
    node_u, node_v = np.meshgrid(-1.0 + h * np.arange(nu), -1.0 + h * np.arange(nv))
    nxd, nyd = pixels_to_normalized(camera, node_u, node_v)
    node_x, node_y, _ = undistort(nxd, nyd, camera.dist, camera.model)
    node_x, node_y = np.nan_to_num(node_x), np.nan_to_num(node_y)
    cols = np.arange(width, dtype=float)
    n_phases = s * s
    # Per phase, the nodes interpolated along u to that phase's columns: (P, nv, W).
    fu = np.clip((cols[None, :] + across[:, None] + 1.0) / h, 0.0, nu - 1.000001)
    iu = np.floor(fu).astype(np.intp)
    wu = fu - iu
    gx = node_x[:, iu] * (1.0 - wu) + node_x[:, iu + 1] * wu        # (nv, P, W)
    gy = node_y[:, iu] * (1.0 - wu) + node_y[:, iu + 1] * wu
    gx, gy = gx.transpose(1, 0, 2).copy(), gy.transpose(1, 0, 2).copy()
    u = cols[None, None, :] + across[:, None, None]                  # (P, 1, W)
    phase = np.arange(n_phases)[:, None]
    n_rows = max(1, int(rows_per_band))
    work = ([np.empty((n_phases, n_rows, width)) for _ in range(12)] if family == "brown5"
            else None)
    for r0 in range(0, height, n_rows):
        r1 = min(height, r0 + n_rows)
        v = np.arange(r0, r1, dtype=float)[None, :] + down[:, None]  # (P, rows)
        fv = np.clip((v + 1.0) / h, 0.0, nv - 1.000001)
        iv = np.floor(fv).astype(np.intp)
        wv = (fv - iv)[:, :, None]
        x = gx[phase, iv] * (1.0 - wv) + gx[phase, iv + 1] * wv     # (P, rows, W)
        y = gy[phase, iv] * (1.0 - wv) + gy[phase, iv + 1] * wv
        yd = np.broadcast_to(((v - camera.cy) / camera.fy)[:, :, None], x.shape)
        xd = (u - camera.cx - camera.skew * yd) / camera.fx
        if family != "brown5":
            x, y, n_failed = _solve_general(x, y, xd, yd, camera, tol)
            yield r0, r1, x, y, n_failed
            continue
        w = work if r1 - r0 == n_rows else [b[:, : r1 - r0] for b in work]
        with np.errstate(all="ignore"):
            _newton_step_inplace(x, y, xd, yd, dist, w)
            bad = ~(_residual_norm_inplace(x, y, xd, yd, dist, w) < tol)
        n_failed = 0
        if bad.any():
            yd_full = np.ascontiguousarray(yd)
            x[bad], y[bad], ok = undistort(xd[bad], yd_full[bad], dist, tol=tol)
            n_failed = int(np.count_nonzero(~ok))
        yield r0, r1, x, y, n_failed


def _solve_general(x0, y0, xd, yd, camera: CameraModel, tol: float):
    """Rays of a band of samples of a lens other than the 5-term one, by :func:`undistort`
    from the interpolated ``(x0, y0)``; where that fails, again from its own start."""
    x, y, ok = undistort(xd, yd, camera.dist, camera.model, x0=x0, y0=y0, tol=tol)
    if not ok.all():
        bad = ~ok
        yd_full = np.ascontiguousarray(np.broadcast_to(yd, xd.shape))
        x[bad], y[bad], ok[bad] = undistort(xd[bad], yd_full[bad], camera.dist, camera.model,
                                            tol=tol)
    return x, y, int(np.count_nonzero(~ok))
