"""Iterative refinement of the control points (A. Datta, J.-S. Kim, T. Kanade, "Accurate
camera calibration using iterative refinement of control points", ICCV Workshops 2009).

With the current calibration, each view is undistorted and unprojected onto the board plane
(the fronto-parallel view), where every corner is an undistorted, unforeshortened saddle
at a known place. There each corner is re-localized, and mapped back into the original image
through the same model. Recalibrating on the new corners and repeating converges in a few
rounds.

Re-localization uses the point symmetry of the pattern about each corner (as in T. Schöps
et al., "Why having 10,000 parameters in your camera model is better than twelve", CVPR
2020): the corner is the board-plane point ``q`` that minimizes

    sum_d  w(d) * (I(P(q + d)) - I(P(q - d)))^2

over offsets ``d`` in a disc of ``SYMMETRY_RADIUS`` squares, where ``P`` projects board points
into the image with the current model and ``I`` is the image, interpolated bicubically. A
checkerboard is point-symmetric about every inner corner, and so is its image under any
point-symmetric blur once mapped back to the plane (locally an affine map), so this estimate
is unbiased where a detector's square window in the tilted, distorted image is not. Sampling
the original image through the model (rather than a resampled fronto-parallel image) keeps
one interpolation between the data and the estimate. A bowed board
(:mod:`.board_warp`) is sampled on its bowed surface: over the half-square disc the bow is a
plane to within microns, so the symmetry holds there as well.
"""

from __future__ import annotations

from collections.abc import Sequence

import cv2
import numpy as np

from ..board.spec import BoardSpec
from ..geometry.camera import CameraModel
from .board_warp import BoardWarp

SYMMETRY_RADIUS = 0.55  # squares
GN_ITERATIONS = 10


def _offsets(board: BoardSpec, square_px: float) -> tuple[np.ndarray, np.ndarray]:
    """Half-plane offsets (board units) about a corner, ~1 image pixel apart, and weights."""
    s = board.square_m
    spacing = s / max(square_px, 4.0)
    n = int(np.ceil(SYMMETRY_RADIUS * s / spacing))
    g = np.arange(-n, n + 1) * spacing
    dx, dy = np.meshgrid(g, g)
    dx, dy = dx.ravel(), dy.ravel()
    r = np.hypot(dx, dy)
    half = (dy > 0) | ((dy == 0) & (dx > 0))
    keep = half & (r <= SYMMETRY_RADIUS * s) & (r >= 0.5 * spacing)
    d = np.column_stack([dx[keep], dy[keep]])
    w = np.exp(-0.5 * (r[keep] / (0.5 * SYMMETRY_RADIUS * s)) ** 2)
    return d, w


def _sample(image: np.ndarray, uv: np.ndarray) -> np.ndarray:
    """Bicubic samples of ``image`` at pixels ``uv``, shape (..., 2) -> (...)."""
    flat = uv.reshape(-1, 2).astype(np.float32)
    n = len(flat)
    cols = 4096
    rows = int(np.ceil(n / cols))
    pad = np.full((rows * cols, 2), -1.0, np.float32)
    pad[:n] = flat
    mx = pad[:, 0].reshape(rows, cols)
    my = pad[:, 1].reshape(rows, cols)
    out = cv2.remap(image, mx, my, cv2.INTER_CUBIC, borderMode=cv2.BORDER_REFLECT)
    return out.reshape(-1)[:n].reshape(uv.shape[:-1])


def symmetric_corners(
    gray: np.ndarray, camera: CameraModel, R_cam_board: np.ndarray, t_cam_board: np.ndarray,
    board: BoardSpec, *, square_px: float | None = None, start_uv: np.ndarray | None = None,
    warp: BoardWarp | None = None,
) -> np.ndarray:
    """Re-localize the corners of one view by point symmetry in the board plane.

    Parameters
    ----------
    gray : ndarray, shape (H, W)
        The original image.
    camera, R_cam_board, t_cam_board
        The current estimate of the intrinsics and this view's pose.
    board : BoardSpec
    square_px : float, optional
        Typical size of a square in the image (sets the sampling density); measured from
        the projection when not given.
    start_uv : ndarray, shape (cols * rows, 2), optional
        Where to start (the corners of the previous round); the board's nominal corners
        otherwise.
    warp : BoardWarp, optional
        The board's current estimated bow (flat without it).

    Returns
    -------
    ndarray, shape (cols * rows, 2)
        Corner pixels in the original (distorted) image; NaN where a corner did not
        converge near its predicted place (it then keeps its previous position).
    """
    img = np.asarray(gray, np.float32)
    gx_img = cv2.Sobel(img, cv2.CV_32F, 1, 0, ksize=3, scale=0.125)
    gy_img = cv2.Sobel(img, cv2.CV_32F, 0, 1, ksize=3, scale=0.125)
    obj = board.object_points()
    if warp is None:
        warp = BoardWarp.for_board(board)

    def project_xy(xy: np.ndarray) -> np.ndarray:
        return camera.project(np.column_stack([xy, warp.height(xy)]), R_cam_board,
                              t_cam_board)

    if square_px is None:
        uv0 = project_xy(obj[:, :2]).reshape(board.rows, board.cols, 2)
        square_px = float(np.median(np.linalg.norm(np.diff(uv0, axis=1), axis=2)))
    d, w = _offsets(board, square_px)
    sw = np.sqrt(w)
    m = d.shape[0]
    q = obj[:, :2].copy()
    if start_uv is not None:
        q0 = board_plane_points(camera, R_cam_board, t_cam_board, start_uv, warp=warp)
        ok = np.all(np.isfinite(q0), axis=1) & (np.linalg.norm(q0 - q, axis=1)
                                                 < 0.1 * board.square_m)
        q[ok] = q0[ok]
    h = 0.25 * board.square_m / max(square_px, 4.0)

    for _ in range(GN_ITERATIONS):
        # Local Jacobian of the board-to-image map at each corner (for the GN step only).
        p0 = project_xy(q)
        A = np.stack([(project_xy(q + [h, 0.0]) - p0) / h,
                      (project_xy(q + [0.0, h]) - p0) / h], axis=2)  # (K, 2, 2)
        pts = np.concatenate([q[:, None, :] + d[None], q[:, None, :] - d[None]], axis=1)
        uv = project_xy(pts.reshape(-1, 2)).reshape(len(q), 2 * m, 2)
        vals = _sample(img, uv)
        gu = _sample(gx_img, uv)
        gv = _sample(gy_img, uv)
        r0 = (vals[:, :m] - vals[:, m:]) * sw
        # d I(P(q +- d)) / d q = grad I . A
        jac_p = np.stack([gu * A[:, None, 0, 0] + gv * A[:, None, 1, 0],
                          gu * A[:, None, 0, 1] + gv * A[:, None, 1, 1]], axis=2)
        J = (jac_p[:, :m] - jac_p[:, m:]) * sw[None, :, None]  # (K, m, 2)
        jx, jy = J[..., 0], J[..., 1]
        a = np.sum(jx * jx, axis=1)
        b = np.sum(jx * jy, axis=1)
        c = np.sum(jy * jy, axis=1)
        gx = np.sum(jx * r0, axis=1)
        gy = np.sum(jy * r0, axis=1)
        det = a * c - b * b
        ok = det > 1e-12 * np.maximum(a * c, 1e-30)
        det = np.where(ok, det, 1.0)
        step = -np.column_stack([(c * gx - b * gy) / det, (-b * gx + a * gy) / det])
        step[~ok] = 0.0
        limit = 0.1 * board.square_m
        norm = np.linalg.norm(step, axis=1, keepdims=True)
        step = np.where(norm > limit, step * limit / np.maximum(norm, 1e-30), step)
        q = q + step
        if np.max(np.linalg.norm(step, axis=1)) < 1e-3 * h:
            break
    out = project_xy(q)
    drift = np.linalg.norm(q - obj[:, :2], axis=1)
    out[drift > 0.25 * board.square_m] = np.nan
    return out


def board_plane_points(camera: CameraModel, R_cam_board: np.ndarray, t_cam_board: np.ndarray,
                       uv: np.ndarray, *, warp: BoardWarp | None = None) -> np.ndarray:
    """Where the viewing rays of pixels, shape (N, 2), meet the board: board (x, y).

    The board is the plane ``z = 0``, or the bowed surface of ``warp`` (reached from the
    plane by fixed-point steps: the bow's slope is a few thousandths).
    """
    rays = camera.rays(np.nan_to_num(np.asarray(uv, float)))
    Rt = np.asarray(R_cam_board).T
    d = rays @ Rt.T  # ray directions in the board frame
    o = -Rt @ np.asarray(t_cam_board).reshape(3)  # camera centre in the board frame
    dz = np.where(np.abs(d[:, 2]) < 1e-12, np.nan, d[:, 2])
    lam = -o[2] / dz
    out = o[None, :2] + lam[:, None] * d[:, :2]
    if warp is not None and not warp.is_flat:
        for _ in range(4):
            lam = (warp.height(out) - o[2]) / dz
            out = o[None, :2] + lam[:, None] * d[:, :2]
    out[~np.all(np.isfinite(uv), axis=1)] = np.nan
    return out


def refine_control_points(
    images: Sequence[np.ndarray], camera: CameraModel,
    R_cam_board: Sequence[np.ndarray], t_cam_board: Sequence[np.ndarray], board: BoardSpec,
    start_uv: Sequence[np.ndarray] | None = None, warp: BoardWarp | None = None,
) -> list[np.ndarray]:
    """:func:`symmetric_corners` for every view, shape (cols * rows, 2) each."""
    starts = start_uv if start_uv is not None else [None] * len(images)
    return [symmetric_corners(g, camera, R, t, board, start_uv=s, warp=warp)
            for g, R, t, s in zip(images, R_cam_board, t_cam_board, starts, strict=True)]
