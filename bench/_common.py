"""Shared helpers for the benchmarks: ground-truth matching and OpenCV reference runs."""

from __future__ import annotations

import cv2
import numpy as np
from scipy.spatial import cKDTree


def match_to_truth(detected: np.ndarray, truth: np.ndarray, tol_px: float = 8.0):
    """Reorder ``truth`` to the detector's corner order (detectors may turn a symmetric board).

    Returns the reordered truth, shape (N, 2), or None when the corners do not match.
    """
    d, idx = cKDTree(truth).query(detected)
    if np.max(d) > tol_px or len(set(idx.tolist())) != len(idx):
        return None
    return truth[idx]


def opencv_detect(gray: np.ndarray, pattern: tuple[int, int], how: str):
    """OpenCV's own detections: ``"sb"``, or ``"classic5"`` / ``"classic11"`` (cornerSubPix
    window 5x5 / 11x11)."""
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
    """``cv2.calibrateCamera`` with its default model (5 terms, no skew)."""
    obj = [object_points.astype(np.float32)] * len(corners)
    img = [c.astype(np.float32).reshape(-1, 1, 2) for c in corners]
    _rms, K, D, rv, tv = cv2.calibrateCamera(obj, img, size, None, None)
    return K, D.reshape(-1)[:5], [cv2.Rodrigues(r)[0] for r in rv], [t.reshape(3) for t in tv]


def rms(e: np.ndarray) -> float:
    e = np.asarray(e).reshape(-1, 2)
    return float(np.sqrt(np.mean(np.sum(e * e, axis=1))))
