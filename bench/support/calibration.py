"""The calibration benchmarks' reference runs: OpenCV's detections and calibrations with
explicit stopping criteria, and ground truth put in a detector's corner order."""

from __future__ import annotations

import itertools

import cv2
import numpy as np

# The reference's stopping criteria, stated rather than left to OpenCV's defaults (30
# iterations, machine epsilon): at most 1000 iterations, or a step below 1e-12.
OPENCV_CRITERIA = (cv2.TERM_CRITERIA_COUNT + cv2.TERM_CRITERIA_EPS, 1000, 1e-12)


def board_symmetries(object_points: np.ndarray) -> list[np.ndarray]:
    """The corner permutations that map a board's grid onto itself.

    A detector may start its corner order at another corner of a symmetric board, or read
    it column by column; each such order is one of these permutations (a turn of the board
    in its plane, or a flip, which is a turn about an axis in the plane).

    Parameters
    ----------
    object_points : ndarray, shape (N, 3)
        The board's corners, in the detector's nominal order.

    Returns
    -------
    list of ndarray of int, shape (N,)
        ``p`` such that corner ``i`` of a turned order is corner ``p[i]`` of the nominal
        one; the identity first.
    """
    xy = object_points[:, :2] - object_points[:, :2].mean(axis=0)
    scale = np.abs(xy).max() or 1.0
    out: list[np.ndarray] = []
    for swap, sx, sy in itertools.product((False, True), (1, -1), (1, -1)):
        moved = (xy[:, ::-1] if swap else xy) * (sx, sy)
        d = np.linalg.norm(moved[:, None, :] - xy[None, :, :], axis=2)
        p = d.argmin(axis=1)
        if d[np.arange(len(p)), p].max() < 1e-9 * scale and len(set(p.tolist())) == len(p):
            if not any(np.array_equal(p, q) for q in out):
                out.append(p)
    return out


def truth_in_detected_order(detected: np.ndarray, truth: np.ndarray,
                            object_points: np.ndarray) -> np.ndarray:
    """Ground-truth corners in a detector's corner order.

    The order is chosen among the board's symmetries (:func:`board_symmetries`) as the one
    that puts the truth nearest the detections; no detection is refused, however far off
    (what a view's wrong corners cost is part of the figure).

    Parameters
    ----------
    detected : ndarray, shape (N, 2)
    truth : ndarray, shape (N, 2)
        The true corners in the board's nominal order.
    object_points : ndarray, shape (N, 3)

    Returns
    -------
    ndarray, shape (N, 2)
    """
    perms = board_symmetries(object_points)
    cost = [float(np.mean(np.linalg.norm(detected - truth[p], axis=1))) for p in perms]
    return truth[perms[int(np.argmin(cost))]]


def opencv_detect(gray: np.ndarray, pattern: tuple[int, int], how: str):
    """OpenCV's own detections: ``"sb"``, or ``"classic5"`` / ``"classic11"`` (cornerSubPix
    window 5x5 / 11x11). Returns the corners, shape (N, 2), or None when not found."""
    if how == "sb":
        flags = cv2.CALIB_CB_NORMALIZE_IMAGE | cv2.CALIB_CB_EXHAUSTIVE | cv2.CALIB_CB_ACCURACY
        ok, c = cv2.findChessboardCornersSB(gray, pattern, flags=flags)
        return c.reshape(-1, 2).astype(float) if ok else None
    win = 5 if how == "classic5" else 11
    ok, c = cv2.findChessboardCorners(
        gray, pattern, flags=cv2.CALIB_CB_ADAPTIVE_THRESH | cv2.CALIB_CB_NORMALIZE_IMAGE)
    if not ok:
        return None
    crit = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 100, 1e-4)
    c = cv2.cornerSubPix(gray, c, (win // 2, win // 2), (-1, -1), crit)
    return c.reshape(-1, 2).astype(float)


def opencv_calibrate(object_points: np.ndarray, corners: list[np.ndarray], size):
    """``cv2.calibrateCamera`` with its default model (5 terms, no skew) and
    :data:`OPENCV_CRITERIA`.

    Returns
    -------
    K : ndarray, shape (3, 3)
    D : ndarray, shape (5,)
    R : list of ndarray, shape (3, 3)
        Board poses, one per view.
    t : list of ndarray, shape (3,)
    """
    obj = [object_points.astype(np.float32)] * len(corners)
    img = [c.astype(np.float32).reshape(-1, 1, 2) for c in corners]
    _rms, K, D, rv, tv = cv2.calibrateCamera(obj, img, size, None, None,
                                             criteria=OPENCV_CRITERIA)
    return K, D.reshape(-1)[:5], [cv2.Rodrigues(r)[0] for r in rv], [t.reshape(3) for t in tv]


def opencv_calibrate_model(object_points: np.ndarray, corners: list[np.ndarray], size,
                           coefficients: int):
    """``cv2.calibrateCamera`` with the 5, 8 (rational) or 12-coefficient (rational and thin
    prism) model and :data:`OPENCV_CRITERIA`. Returns ``K``, shape (3, 3), and the
    distortion, shape (coefficients,)."""
    flags = {5: 0, 8: cv2.CALIB_RATIONAL_MODEL,
             12: cv2.CALIB_RATIONAL_MODEL | cv2.CALIB_THIN_PRISM_MODEL}[coefficients]
    obj = [object_points.astype(np.float32)] * len(corners)
    img = [c.astype(np.float32).reshape(-1, 1, 2) for c in corners]
    _rms, K, D, _rv, _tv = cv2.calibrateCamera(obj, img, size, None, None, flags=flags,
                                               criteria=OPENCV_CRITERIA)
    return K, D.reshape(-1)[:coefficients]


def opencv_calibrate_fisheye(object_points: np.ndarray, corners: list[np.ndarray], size):
    """``cv2.fisheye.calibrate`` (Kannala-Brandt, 4 coefficients, skew held at 0) with
    :data:`OPENCV_CRITERIA`. Returns ``K``, shape (3, 3), and the coefficients, shape (4,),
    or None when OpenCV fails (it refuses ill-conditioned views)."""
    obj = [object_points.reshape(-1, 1, 3).astype(np.float64)] * len(corners)
    img = [c.reshape(-1, 1, 2).astype(np.float64) for c in corners]
    flags = cv2.fisheye.CALIB_RECOMPUTE_EXTRINSIC | cv2.fisheye.CALIB_FIX_SKEW
    try:
        _rms, K, D, _rv, _tv = cv2.fisheye.calibrate(obj, img, size, None, None, flags=flags,
                                                     criteria=OPENCV_CRITERIA)
    except cv2.error:
        return None
    return K, D.reshape(-1)[:4]


def rms(e: np.ndarray) -> float:
    """Root mean square of 2D residuals, shape (..., 2): over the points of their norms."""
    e = np.asarray(e).reshape(-1, 2)
    return float(np.sqrt(np.mean(np.sum(e * e, axis=1))))
