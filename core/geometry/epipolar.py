"""Epipolar geometry of a calibrated pair: E, F, epipolar lines and distances.

For the rig's first camera (left) and second (right), with ``x_r = R x_l + t``:
``E = [t]_x R`` and ``F = K_r^-T E K_l^-1``, acting on *undistorted* pixels. Distances are
measured in undistorted pixels of the image the line is drawn in.
"""

from __future__ import annotations

import numpy as np

from .camera import CameraModel
from .rotations import skew_matrix


def essential_matrix(R_right_left: np.ndarray, t_right_left: np.ndarray) -> np.ndarray:
    """``E = [t]_x R``, shape (3, 3)."""
    return skew_matrix(t_right_left) @ np.asarray(R_right_left, float)


def fundamental_matrix(left: CameraModel, right: CameraModel, R_right_left: np.ndarray,
                       t_right_left: np.ndarray) -> np.ndarray:
    """``F`` with ``x_r^T F x_l = 0`` for undistorted pixels, normalized to ``|F| = 1``."""
    F = np.linalg.inv(right.K).T @ essential_matrix(R_right_left, t_right_left) @ np.linalg.inv(
        left.K)
    return F / np.linalg.norm(F)


def _homog(uv: np.ndarray) -> np.ndarray:
    return np.column_stack([uv, np.ones(len(uv))])


def epipolar_lines_in_right(F: np.ndarray, uv_left_undistorted: np.ndarray) -> np.ndarray:
    """Lines ``(a, b, c)`` with ``a u + b v + c = 0`` in the right image, shape (N, 3),
    normalized so that ``a^2 + b^2 = 1``."""
    lines = _homog(uv_left_undistorted) @ F.T
    return lines / np.linalg.norm(lines[:, :2], axis=1, keepdims=True)


def epipolar_lines_in_left(F: np.ndarray, uv_right_undistorted: np.ndarray) -> np.ndarray:
    """Lines in the left image of right-image points, shape (N, 3), normalized."""
    lines = _homog(uv_right_undistorted) @ F
    return lines / np.linalg.norm(lines[:, :2], axis=1, keepdims=True)


def symmetric_epipolar_distance(F: np.ndarray, uv_left_u: np.ndarray, uv_right_u: np.ndarray
                                ) -> np.ndarray:
    """Mean of the distance of each right point from its line and of each left point from
    its line, in undistorted pixels, shape (N,)."""
    dr = np.abs(np.sum(epipolar_lines_in_right(F, uv_left_u) * _homog(uv_right_u), axis=1))
    dl = np.abs(np.sum(epipolar_lines_in_left(F, uv_right_u) * _homog(uv_left_u), axis=1))
    return 0.5 * (dr + dl)
