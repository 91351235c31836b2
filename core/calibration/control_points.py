"""Iterative refinement of the control points (A. Datta, J.-S. Kim, T. Kanade, "Accurate
camera calibration using iterative refinement of control points", ICCV Workshops 2009).

With the current calibration, each view is undistorted and warped to a fronto-parallel
image of the board, in which every corner is an undistorted, unforeshortened saddle at a
known place. The corners are re-localized there, where the detector's symmetric window is
unbiased, and mapped back into the original image through the same model. Recalibrating on
the new corners and repeating converges in a few rounds.
"""

from __future__ import annotations

from collections.abc import Sequence

import cv2
import numpy as np

from ..board_spec import BoardSpec
from ..camera import CameraModel


def fronto_parallel_corners(
    gray: np.ndarray, camera: CameraModel, R_cam_board: np.ndarray, t_cam_board: np.ndarray,
    board: BoardSpec, *, pixels_per_square: float = 32.0,
) -> np.ndarray:
    """Re-localize the corners of one view in its fronto-parallel image.

    Parameters
    ----------
    gray : ndarray, shape (H, W)
        The original image.
    camera, R_cam_board, t_cam_board
        The current estimate of the intrinsics and this view's pose.
    board : BoardSpec
    pixels_per_square : float
        Resolution of the fronto-parallel image.

    Returns
    -------
    ndarray, shape (cols * rows, 2)
        Corner pixels in the original (distorted) image; NaN where a corner could not be
        re-localized (it then keeps no vote in the next fit).
    """
    s = board.square_m
    ppm = pixels_per_square / s
    margin = pixels_per_square  # one square around the inner corners
    w = int(np.ceil((board.cols - 1) * pixels_per_square + 2 * margin)) + 1
    h = int(np.ceil((board.rows - 1) * pixels_per_square + 2 * margin)) + 1
    jj, ii = np.mgrid[0:h, 0:w]
    bx = (ii.ravel() - margin) / ppm
    by = (jj.ravel() - margin) / ppm
    pts = np.column_stack([bx, by, np.zeros_like(bx)])
    uv = camera.project(pts, R_cam_board, t_cam_board)
    mapx = uv[:, 0].reshape(h, w).astype(np.float32)
    mapy = uv[:, 1].reshape(h, w).astype(np.float32)
    canon = cv2.remap(gray, mapx, mapy, cv2.INTER_CUBIC, borderMode=cv2.BORDER_REPLICATE)
    obj = board.object_points()
    guess = (obj[:, :2] * ppm + margin).astype(np.float32).reshape(-1, 1, 2)
    half = int(max(2, round(0.3 * pixels_per_square)))
    criteria = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 100, 1e-5)
    found = cv2.cornerSubPix(canon, guess.copy(), (half, half), (-1, -1), criteria)
    found = found.reshape(-1, 2).astype(float)
    moved = np.linalg.norm(found - guess.reshape(-1, 2), axis=1)
    back = np.column_stack([(found - margin) / ppm, np.zeros(len(found))])
    out = camera.project(back, R_cam_board, t_cam_board)
    out[moved > 0.25 * pixels_per_square] = np.nan
    return out


def refine_control_points(
    images: Sequence[np.ndarray], camera: CameraModel,
    R_cam_board: Sequence[np.ndarray], t_cam_board: Sequence[np.ndarray], board: BoardSpec,
    *, pixels_per_square: float | None = None,
) -> list[np.ndarray]:
    """:func:`fronto_parallel_corners` for every view.

    ``pixels_per_square`` defaults to the board's median square size in the images (at
    least 24 px), so the fronto-parallel images keep the detail of the originals.
    """
    if pixels_per_square is None:
        sizes = []
        for R, t in zip(R_cam_board, t_cam_board, strict=True):
            uv = camera.project(board.object_points(), R, t).reshape(board.rows, board.cols, 2)
            sizes.append(np.median(np.linalg.norm(np.diff(uv, axis=1), axis=2)))
        pixels_per_square = float(max(24.0, np.median(sizes)))
    return [fronto_parallel_corners(g, camera, R, t, board, pixels_per_square=pixels_per_square)
            for g, R, t in zip(images, R_cam_board, t_cam_board, strict=True)]
